# rl-baselines3-zoo format: one entry per env id, `default` for the rest. Keys other than
# n_timesteps, policy, n_envs and env_kwargs are TD3 keyword arguments.
# SensorimotorPointMaze-UMaze-v3 (the maze extra): one fixed goal, sparse reward, episodes end at
# the goal; the observation is the env's goal-conditioned Dict, hence MultiInputPolicy. Gaussian
# action noise (sigma 0.3 of the [-1, 1] force range), the zoo's way to write it.
SensorimotorPointMaze-UMaze-v3:
  n_timesteps: 30000
  policy: MultiInputPolicy
  learning_starts: 1000
  learning_rate: 0.001
  batch_size: 256
  gamma: 0.99
  noise_type: normal
  noise_std: 0.3
  policy_kwargs: "dict(net_arch=[64, 64])"
SensorimotorPointMaze-Medium-v3:
  n_timesteps: 100000
  policy: MultiInputPolicy
  learning_starts: 1000
  learning_rate: 0.001
  batch_size: 256
  gamma: 0.99
  noise_type: normal
  noise_std: 0.3
  policy_kwargs: "dict(net_arch=[64, 64])"
default:
  n_timesteps: 50000
  policy: MlpPolicy
