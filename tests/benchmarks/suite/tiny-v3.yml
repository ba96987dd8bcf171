# A tiny suite in the levels format (geometry-v3) on worlds no suite ships: a made-up zigzag
# grid read at three quality levels, and a made-up RovingEye image size with the normalised
# score, the oracle's fresh draws of starts and the optimal-policy band.
name: tiny-levels
version: 3
seeds: 5
algorithms: [lspi, a2c]
families:
  lspi: [lspi]
  policy: [a2c, ppo]
checkpoints: 2
measures: [graded_error, procrustes_error]
band: {policies: 3}
reading:
  levels: {below: 0.5, competence: 0.8, full: 1.0}
  primary: competence
  snapshots: 20
  coarse: 5
margin: {floor: 0.01, fresh_starts: 2}
quick: {experiments: [grid/zigzag], seeds: 2}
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
    budget: {lspi: 600, policy: 800, a2c: 1200}
  eye/small:
    description: RovingEye with a 9-pixel eye, 16 moves
    env: RovingEye-v0
    env_kwargs: {action_type: discrete16, eye_size: 9}
    starts: 12
    quality: normalized_score
    levels: {full: 0.95}
    budget: {policy: 2000}
    skip:
      lspi: LSPI's features do not scale to eye observations
