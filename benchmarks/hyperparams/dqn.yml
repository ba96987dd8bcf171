# rl-baselines3-zoo format. GridWorld-v0 (10x10 open): near-optimal within ~10k steps.
GridWorld-v0:
  n_timesteps: 20000
  policy: MlpPolicy
  learning_starts: 1000
  exploration_fraction: 0.5
  train_freq: 1
  target_update_interval: 500
  learning_rate: 0.001
  gamma: 0.95
default:
  n_timesteps: 50000
  policy: MlpPolicy
