# The geometry suite, version 0: which algorithm's policies know more geometry, on which worlds?
# Format: docs/suite.md. A changed experiment, budget or measure is a new version (a results
# folder remembers the version it was made with and refuses another).
name: geometry
version: 0
seeds: 3
# Learners; `smembed suite run --algos` may name any other registry name or package.module:Class.
algorithms: [lspi, dqn, qrdqn, ppo, a2c, trpo]
# Algorithm families share a training budget (LSPI's budget is its number of samples).
families:
  lspi: [lspi]
  value: [dqn, qrdqn]
  policy: [ppo, a2c, trpo]
# Embedding checkpoints per learner, evenly spaced, besides the untrained and the final policy
# (LSPI: one per policy iteration).
checkpoints: 4
# Error columns of the embedding report that are scored; the first is the geometry score's.
measures: [procrustes_error, graded_error]
# What --quick runs: fewer experiments and seeds, budgets scaled down.
quick:
  experiments: [grid/open, eye/ballistic]
  algorithms: [lspi, ppo, a2c]
  seeds: 2
  budget_scale: 0.25
# Off-policy learners update every 4 steps (rl-zoo's Atari setting; every step is 4x the time).
x-value-hyperparams: &value
  dqn: {train_freq: 4}
  qrdqn: {train_freq: 4}
experiments:
  grid/open:
    description: 10 x 10, no walls, goal in a corner
    env: GridWorld-v0
    env_kwargs: {layout: open}
    starts: all
    quality: optimality
    budget: {lspi: 4000, value: 6000, policy: 6000}
    hyperparams: *value
  grid/four-rooms:
    description: Sutton, Precup & Singh's four rooms (11 x 11)
    env: GridWorld-v0
    env_kwargs: {layout: four-rooms}
    starts: all
    quality: optimality
    budget: {lspi: 6000, value: 8000, policy: 8000}
    hyperparams: *value
  grid/barrier:
    description: a wall between cells adjacent in the world (the paper's Figure 2)
    env: GridWorld-v0
    env_kwargs: {layout: barrier}
    starts: all
    quality: optimality
    budget: {lspi: 4000, value: 6000, policy: 6000}
    hyperparams: *value
  grid/u-maze:
    description: a U-shaped corridor
    env: GridWorld-v0
    env_kwargs: {layout: u-maze}
    starts: all
    quality: optimality
    budget: {lspi: 4000, value: 6000, policy: 6000}
    hyperparams: *value
  grid/open-8:
    description: the open grid with 8 moves (diagonals)
    env: GridWorld-v0
    env_kwargs: {layout: open, n_actions: 8}
    starts: all
    quality: optimality
    budget: {lspi: 8000, value: 6000, policy: 6000}
    hyperparams: *value
  eye/china-16:
    description: RovingEye on china.jpg, 16 discrete moves
    env: RovingEye-v0
    env_kwargs: {action_type: discrete16}
    starts: 48
    quality: mean_score
    budget: {value: 16000, policy: 16000}
    hyperparams: *value
    skip:
      lspi: LSPI's tabular and RBF features do not scale to 784-pixel eye observations
  eye/china-continuous:
    description: RovingEye on china.jpg, continuous moves of up to 5 px per coordinate
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    starts: 48
    quality: mean_score
    budget: {policy: 16000}
  eye/ballistic:
    description: RovingEye on china.jpg, one jump per episode
    env: RovingEyeBallistic-v0
    env_kwargs: {}
    starts: 48
    quality: mean_score
    budget: {policy: 10000}
