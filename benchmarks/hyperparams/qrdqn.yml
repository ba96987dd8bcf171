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
# RovingEye-v0 (16 moves): 25 quantiles and PPO's pooled eye (ppo.yml); without this entry SB3's
# 200 quantiles on the 784 raw pixels cost ~310 s a trial at 16k steps in the v0 suite.
RovingEye-v0:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 16
  learning_starts: 1000
  buffer_size: 50000
  batch_size: 128
  learning_rate: 0.0005
  train_freq: 1
  n_steps: 5
  target_update_interval: 500
  exploration_fraction: 0.2
  exploration_final_eps: 0.05
  gamma: 0.9
  policy_kwargs: "dict(n_quantiles=25, net_arch=[128, 128], features_extractor_class=PooledEyeExtractor)"
default:
  n_timesteps: 50000
  policy: MlpPolicy
