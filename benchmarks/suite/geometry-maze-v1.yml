# The geometry suite on gymnasium-robotics' PointMaze (the maze extra), version 1: an extra suite
# file beside the default (geometry-v<N>.yml), run with `smembed suite run --suite <this file>`.
# Not in the default run: its learners are the continuous-control ones (SAC, TD3, PPO; LSPI, DQN
# and QR-DQN cannot act in its 2-D force space), and SAC and TD3 make a gradient step per env
# step, which the default run's CPU budget does not hold. Format: docs/suite.md (geometry-v1).
name: geometry-maze
version: 1
seeds: 3
algorithms: [sac, td3, ppo]
families:
  offpolicy: [sac, td3]
  policy: [ppo]
checkpoints: 5
measures: [graded_error, procrustes_error]
quick:
  experiments: [maze/point-umaze]
  seeds: 2
  budget_scale: 0.25
experiments:
  maze/point-umaze:
    description: PointMaze UMaze (MuJoCo), 2-D forces to one goal at an end of the U
    env: SensorimotorPointMaze-UMaze-v3
    starts: 35
    quality: success_rate
    competence: 0.9
    # `smembed reproduce beyond-maze --seeds 2` (results/beyond-maze): at 5,000 steps SAC and
    # TD3 were competent in 0 of 2 seeds, PPO at 8,192 in 1 of 2; these budgets are larger.
    budget: {offpolicy: 20000, policy: 30000}
