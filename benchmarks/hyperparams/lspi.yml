# rl-baselines3-zoo format. n_timesteps is LSPI's number of samples (uniform random states and
# actions); every policy iteration is one checkpoint. gamma 0.9, tabular features and A = 0.001 I
# are the paper author's choices (see the LSPI docstring, agents/lspi/lspi.py).
GridWorld-v0:
  n_timesteps: 20000
  policy: LinearQPolicy
  gamma: 0.9
  features: tabular
  ridge: 0.001
default:
  n_timesteps: 50000
  policy: LinearQPolicy
