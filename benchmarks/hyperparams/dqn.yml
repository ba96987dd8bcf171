# rl-baselines3-zoo format. GridWorld-v0: an update every 4 steps (rl-zoo's Atari setting) and a
# target network refreshed every 100 steps (every 500 left DQN below SPL 0.9 on four-rooms after
# 15k steps; at 100 it reached 0.99-1.0 in 3 of 3 seeds); exploration over the first 30 %.
GridWorld-v0:
  n_timesteps: 20000
  policy: MlpPolicy
  learning_starts: 1000
  exploration_fraction: 0.3
  train_freq: 4
  target_update_interval: 100
  learning_rate: 0.001
  gamma: 0.95
default:
  n_timesteps: 50000
  policy: MlpPolicy
