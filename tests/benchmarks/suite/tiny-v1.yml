# A tiny suite in the geometry-v1 format on a world no suite ships: competence thresholds, a
# budget by algorithm beside the family's, and the optimal-policy band.
name: tiny-comp
version: 1
seeds: 5
algorithms: [lspi, a2c]
families:
  lspi: [lspi]
  policy: [a2c, ppo]
checkpoints: 2
measures: [graded_error, procrustes_error]
band: {policies: 3}
quick: {experiments: [grid/zigzag], seeds: 2, budget_scale: 0.5}
experiments:
  grid/zigzag:
    description: a made-up zigzag of walls (no suite ships it)
    env: GridWorld-v0
    env_kwargs:
      layout: ["G.#...", "..#.#.", "....#.", "##....", "......"]
      max_episode_steps: 40
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 600, policy: 800, a2c: 300}
