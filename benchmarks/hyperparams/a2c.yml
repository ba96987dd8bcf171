# rl-baselines3-zoo format.
GridWorld-v0:
  n_timesteps: 40000
  policy: MlpPolicy
  n_envs: 8
  learning_rate: 0.002
  ent_coef: 0.01
  gamma: 0.95
default:
  n_timesteps: 50000
  policy: MlpPolicy
