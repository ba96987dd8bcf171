# rl-baselines3-zoo format: one entry per env id, `default` for the rest. Keys other than
# n_timesteps, policy, n_envs and env_kwargs are PPO keyword arguments.
# GridWorld-v0 (10x10 open): optimal from every start within ~10k steps on a 2-core CPU.
GridWorld-v0:
  n_timesteps: 20000
  policy: MlpPolicy
  n_envs: 4
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.001
  ent_coef: 0.01
  gamma: 0.95
default:
  n_timesteps: 50000
  policy: MlpPolicy
