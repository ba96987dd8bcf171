# rl-baselines3-zoo format: one entry per env id, `default` for the rest. Keys other than
# n_timesteps, policy, n_envs and env_kwargs are SAC keyword arguments. SAC makes one gradient
# step per environment step (several ms on one CPU thread): budgets are small; the eye is
# pooled 4 x 4 (49 features), which learned faster than 2 x 2 in these budgets.
# RovingEyeBallistic-v0 (one jump per episode, a contextual bandit).
RovingEyeBallistic-v0:
  n_timesteps: 10000
  policy: MlpPolicy
  learning_starts: 500
  learning_rate: 0.001
  policy_kwargs: "dict(net_arch=[64, 64], features_extractor_class=PooledEyeExtractor, features_extractor_kwargs=dict(pool=4))"
# RovingEye-v0 with continuous moves (SAC needs a Box action space): up to 5 px per coordinate
# and step; gamma 0.9 is the env's score_discount.
RovingEye-v0:
  n_timesteps: 20000
  policy: MlpPolicy
  env_kwargs:
    action_type: continuous
  learning_starts: 1000
  learning_rate: 0.001
  gamma: 0.9
  policy_kwargs: "dict(net_arch=[64, 64], features_extractor_class=PooledEyeExtractor, features_extractor_kwargs=dict(pool=4))"
# SensorimotorPointMaze-UMaze-v3 (the maze extra): one fixed goal, sparse reward, episodes end at
# the goal; the observation is the env's goal-conditioned Dict, hence MultiInputPolicy.
SensorimotorPointMaze-UMaze-v3:
  n_timesteps: 30000
  policy: MultiInputPolicy
  learning_starts: 1000
  learning_rate: 0.001
  batch_size: 256
  gamma: 0.99
  policy_kwargs: "dict(net_arch=[64, 64])"
SensorimotorPointMaze-Medium-v3:
  n_timesteps: 100000
  policy: MultiInputPolicy
  learning_starts: 1000
  learning_rate: 0.001
  batch_size: 256
  gamma: 0.99
  policy_kwargs: "dict(net_arch=[64, 64])"
default:
  n_timesteps: 50000
  policy: MlpPolicy
