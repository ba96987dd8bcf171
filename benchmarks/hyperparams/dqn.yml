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
# RovingEye-v0 (16 moves); tuned for v3 (results/tuning-eye/README.md).
RovingEye-v0:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 16
  learning_starts: 1000
  buffer_size: 50000
  batch_size: 128
  learning_rate: 0.001
  train_freq: 1
  n_steps: 5
  target_update_interval: 500
  exploration_fraction: 0.2
  exploration_final_eps: 0.05
  gamma: 0.9
  policy_kwargs: "dict(net_arch=[128, 128], features_extractor_class=PooledEyeExtractor)"
default:
  n_timesteps: 50000
  policy: MlpPolicy
