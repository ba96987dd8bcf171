# Tuning round 2 (results/tuning-medium/README.md): SAC exactly as in round 1 (its Medium entry,
# 4 envs, one gradient step per vector step) at the budget to declare, 100k, on seed 0 (round
# 1's slowest seed: first at 0.9 at 75k): does a 100k run follow the 150k run's curve (it
# shares the checkpoints at 30k, 60k and 90k), and what does a 100k trial cost?
name: tune-medium-r2-sac100k
version: 1
seeds: 1
algorithms: [sac]
checkpoints: 10
measures: [graded_error, procrustes_error]
experiments:
  maze/point-medium:
    description: gymnasium-robotics' PointMaze Medium (MuJoCo), 8 x 8 cells with inner walls
    env: SensorimotorPointMaze-Medium-v3
    starts: 50
    quality: success_rate
    competence: 0.9
    budget: {sac: 100000}
    hyperparams:
      sac: {n_envs: 4, gradient_steps: 1}
