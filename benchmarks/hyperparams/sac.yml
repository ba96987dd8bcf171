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
# SensorimotorPointMaze-* (the maze extra): one fixed goal, episodes end at the goal. With the
# env's own 0/1 reward, its Dict observation (MultiInputPolicy) and 1-step returns, neither SAC
# nor TD3 learned the U within 24-30k steps; with the two changes below both did, SAC in 12k
# steps and TD3 in 18k (results/tuning-maze/README.md). Both are the zoo's keys and both change
# training only (the measurement reads success, not reward):
# - smembed.envs.StepCost: the -1/0 reward of gymnasium-robotics' Fetch tasks (its docstring
#   says why it helps);
# - FlattenObservation, so that n_steps (n-step returns, which SB3 offers for Box observations
#   only) carries the goal's value back 5 steps per update instead of 1.
SensorimotorPointMaze-UMaze-v3: &maze
  n_timesteps: 20000
  policy: MlpPolicy
  env_wrapper:
    - gymnasium.wrappers.FlattenObservation
    - smembed.envs.StepCost: {cost: 1.0}
  learning_starts: 1000
  learning_rate: 0.001
  batch_size: 256
  gamma: 0.99
  n_steps: 5
  policy_kwargs: "dict(net_arch=[64, 64])"
# Medium: the UMaze entry, one gradient step per env step (939-1220 s a 100k trial in
# results/null-models; `reproduce beyond-maze --layout medium` trains it so). geometry-v4 trains
# SAC here with 4 envs and one gradient step per vector step, i.e. one per 4 env steps (`n_envs:
# 4, gradient_steps: 1` in its suite file): in results/tuning-medium/ (150k steps, 5 seeds, load
# ~3 on 2 cores) success reached 0.9 in 5 of 5 seeds, first at 60k-75k, and stayed at 1.00 from
# 90k on; 150k cost 386-498 s a trial.
SensorimotorPointMaze-Medium-v3:
  <<: *maze
  n_timesteps: 100000
default:
  n_timesteps: 50000
  policy: MlpPolicy
