# Tuning round 1 (results/tuning-medium/README.md): SAC and TD3 on the Medium PointMaze with
# their Medium entries (StepCost, FlattenObservation, 5-step returns) but 4 envs and one
# gradient step per 4 env steps (the entries take one per env step: 940-1220 s a trial for SAC's
# 100k in results/null-models), 150k steps, 2 seeds.
name: tune-medium-r1-vec4
version: 1
seeds: 2
algorithms: [sac, td3]
checkpoints: 10
measures: [graded_error, procrustes_error]
experiments:
  maze/point-medium:
    description: gymnasium-robotics' PointMaze Medium (MuJoCo), 8 x 8 cells with inner walls
    env: SensorimotorPointMaze-Medium-v3
    starts: 50
    quality: success_rate
    competence: 0.9
    budget: {sac: 150000, td3: 150000}
    hyperparams:
      sac: {n_envs: 4, gradient_steps: 1}
      td3: {n_envs: 4, gradient_steps: 1}
