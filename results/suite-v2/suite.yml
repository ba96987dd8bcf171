# The geometry suite, version 2: at matched competence, whose policies know more geometry, on
# which worlds? Format: docs/suite.md. A changed experiment, budget or measure is a new version.
# v2 is v1 (the same grid and eye experiments, budgets and learners) with one world more,
# gymnasium-robotics' PointMaze UMaze (maze/point-umaze: the maze extra, MuJoCo), and the
# continuous-control learners for it, SAC and TD3. GridWorld budgets: about the smallest with
# which every learner ended competent (SPL >= 0.9 at the final checkpoint) in tuning runs of 5
# seeds (PPO, A2C, TRPO, LSPI) or 3 (DQN, QR-DQN), with the hyperparameters of
# benchmarks/hyperparams/<algo>.yml. RovingEye budgets are v0's: there most learners do not
# reach 0.9 of the oracle's margin (reported as "competent k of n"). The maze budgets: below.
name: geometry
version: 2
seeds: 5
# Learners; `smembed suite run --algos` may name any other registry name or package.module:Class.
algorithms: [lspi, dqn, qrdqn, ppo, a2c, trpo, sac, td3]
# Algorithm families share a training budget unless the algorithm has its own key (LSPI's budget
# is its number of samples).
families:
  lspi: [lspi]
  value: [dqn, qrdqn]
  policy: [ppo, a2c, trpo]
  offpolicy: [sac, td3]
# Embedding checkpoints per learner, evenly spaced, besides the untrained and the final policy
# (LSPI: one per policy iteration).
checkpoints: 10
# Error columns of the embedding report that are scored; the first is the geometry score's.
measures: [graded_error, procrustes_error]
# The optimal-policy band: optimal policies with random tie-breaks, on the same starts.
band: {policies: 20}
# What --quick runs: fewer experiments, learners and seeds at the full budgets (scaled down, the
# learners are not yet competent and the quick run would show no geometry at competence; these
# three are the cheapest: about 2-3 CPU-minutes in all).
quick:
  experiments: [grid/open, grid/four-rooms, eye/ballistic]
  algorithms: [lspi, ppo, a2c]
  seeds: 2
  budget_scale: 1.0
experiments:
  grid/open:
    description: 10 x 10, no walls, goal in a corner
    env: GridWorld-v0
    env_kwargs: {layout: open}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 4000, value: 15000, ppo: 12000, a2c: 12000, trpo: 14000}
  grid/four-rooms:
    description: Sutton, Precup & Singh's four rooms (11 x 11)
    env: GridWorld-v0
    env_kwargs: {layout: four-rooms}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 6000, dqn: 15000, qrdqn: 25000, ppo: 16000, a2c: 15000, trpo: 20000}
  grid/barrier:
    description: a wall between cells adjacent in the world (the paper's Figure 2)
    env: GridWorld-v0
    env_kwargs: {layout: barrier}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 4000, value: 15000, ppo: 20000, a2c: 15000, trpo: 24000}
  grid/u-maze:
    description: a U-shaped corridor
    env: GridWorld-v0
    env_kwargs: {layout: u-maze}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 4000, dqn: 20000, qrdqn: 15000, ppo: 20000, a2c: 15000, trpo: 24000}
    # DQN stalled at SPL 0.55 in 1 of 3 seeds with 15k steps and 30 % exploration; with 20k,
    # 50 % exploration and batch 64 it reached 1.0 in 3 of 3.
    hyperparams:
      dqn: {exploration_fraction: 0.5, batch_size: 64}
  grid/open-8:
    description: the open grid with 8 moves (diagonals)
    env: GridWorld-v0
    env_kwargs: {layout: open, n_actions: 8}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 8000, value: 15000, ppo: 12000, a2c: 12000, trpo: 20000}
  eye/china-16:
    description: RovingEye on china.jpg, 16 discrete moves
    env: RovingEye-v0
    env_kwargs: {action_type: discrete16}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {value: 16000, policy: 16000}
    skip:
      lspi: LSPI's tabular and RBF features do not scale to 784-pixel eye observations
  eye/china-continuous:
    description: RovingEye on china.jpg, continuous moves of up to 5 px per coordinate
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 16000}
    skip:
      sac: &eye-offpolicy not in v2's CPU budget (a gradient step per env step); v2 adds SAC and TD3 for the maze
      td3: *eye-offpolicy
  eye/ballistic:
    description: RovingEye on china.jpg, one jump per episode
    env: RovingEyeBallistic-v0
    env_kwargs: {}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 10000}
    skip:
      sac: &eye-offpolicy-b not in v2's CPU budget (a gradient step per env step); v2 adds SAC and TD3 for the maze
      td3: *eye-offpolicy-b
  maze/point-umaze:
    description: gymnasium-robotics' PointMaze UMaze (MuJoCo), 2-D forces to a goal at an end of the U
    env: SensorimotorPointMaze-UMaze-v3
    starts: 35
    quality: success_rate
    competence: 0.9
    # Budgets: SAC reached success 1.0 over 35 starts at 12k steps (2 seeds), TD3 at 18k (1
    # seed), PPO at 15k (1 seed), with benchmarks/hyperparams/ (results/tuning-maze/README.md);
    # A2C and TRPO take PPO's budget untuned. DQN, QR-DQN and LSPI cannot act in 2-D forces.
    budget: {offpolicy: 20000, policy: 40000}
