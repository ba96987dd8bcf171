# A tiny suite for the tests: two made-up worlds, small budgets.
name: tiny
version: 1
seeds: 2
algorithms: [lspi, a2c]
families:
  lspi: [lspi]
  policy: [a2c, ppo]
checkpoints: 2
measures: [procrustes_error]
quick: {experiments: [grid/corridor], seeds: 1, budget_scale: 0.5}
experiments:
  grid/corridor:
    description: a made-up room with a pillar
    env: GridWorld-v0
    env_kwargs:
      layout: ["G.....", "..##..", "......", "......"]
      max_episode_steps: 30
    starts: all
    quality: optimality
    budget: {lspi: 800, policy: 600}
  grid/l-room:
    env: GridWorld-v0
    env_kwargs:
      layout: ["....#", "....#", ".....", "G...."]
      n_actions: 8
      max_episode_steps: 30
    starts: 10
    quality: optimality
    budget: {lspi: 800, policy: 600}
