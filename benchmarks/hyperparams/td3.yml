# rl-baselines3-zoo format: one entry per env id, `default` for the rest. Keys other than
# n_timesteps, policy, n_envs and env_kwargs are TD3 keyword arguments.
# SensorimotorPointMaze-* (the maze extra): one fixed goal, episodes end at the goal. With the
# env's own 0/1 reward, its Dict observation (MultiInputPolicy) and 1-step returns, neither SAC
# nor TD3 learned the U within 24-30k steps; with the two changes below both did, SAC in 12k
# steps and TD3 in 18k (results/tuning-maze/README.md). Both are the zoo's keys and both change
# training only (the measurement reads success, not reward):
# - smembed.envs.StepCost: the -1/0 reward of gymnasium-robotics' Fetch tasks (its docstring
#   says why it helps);
# - FlattenObservation, so that n_steps (n-step returns, which SB3 offers for Box observations
#   only) carries the goal's value back 5 steps per update instead of 1.
SensorimotorPointMaze-UMaze-v3: &maze
  n_timesteps: 20000
  policy: MlpPolicy
  env_wrapper:
    - gymnasium.wrappers.FlattenObservation
    - smembed.envs.StepCost: {cost: 1.0}
  learning_starts: 1000
  learning_rate: 0.001
  batch_size: 256
  gamma: 0.99
  n_steps: 5
  noise_type: normal
  noise_std: 0.3
  policy_kwargs: "dict(net_arch=[64, 64])"
SensorimotorPointMaze-Medium-v3:
  <<: *maze
  n_timesteps: 100000
default:
  n_timesteps: 50000
  policy: MlpPolicy
