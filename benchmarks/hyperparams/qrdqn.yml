# rl-baselines3-zoo format (sb3-contrib's QR-DQN). GridWorld-v0: DQN's entry (dqn.yml) with 25
# quantiles instead of 200 (the small network learns as fast and each update is cheaper).
GridWorld-v0:
  n_timesteps: 20000
  policy: MlpPolicy
  learning_starts: 1000
  exploration_fraction: 0.3
  train_freq: 4
  target_update_interval: 100
  learning_rate: 0.001
  gamma: 0.95
  policy_kwargs: "dict(n_quantiles=25)"
default:
  n_timesteps: 50000
  policy: MlpPolicy
