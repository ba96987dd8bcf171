# rl-baselines3-zoo format.
GridWorld-v0:
  n_timesteps: 40000
  policy: MlpPolicy
  n_envs: 8
  learning_rate: 0.002
  ent_coef: 0.01
  gamma: 0.95
# RovingEye-v0 (16 moves): PPO's 16 envs and pooled eye (ppo.yml); gamma 0.9 is the env's
# score_discount. Without it A2C ran 1 env x 5 steps: ~74 s a trial at 16k steps in the v0 suite.
RovingEye-v0:
  n_timesteps: 16000
  policy: MlpPolicy
  n_envs: 16
  n_steps: 8
  gamma: 0.9
  ent_coef: 0.01
  policy_kwargs: "dict(net_arch=[128, 128], features_extractor_class=PooledEyeExtractor)"
# RovingEyeBallistic-v0: PPO's 16 envs, pooled eye and initial spread (ppo.yml); tuned for v3 (results/tuning-eye/README.md).
RovingEyeBallistic-v0:
  n_timesteps: 50000
  policy: MlpPolicy
  n_envs: 16
  n_steps: 8
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-2, features_extractor_class=PooledEyeExtractor, features_extractor_kwargs=dict(pool=4))"
# SensorimotorPointMaze-* (the maze extra): the env's goal-conditioned Dict observation, hence
# MultiInputPolicy; 4 envs as PPO's maze entry, the rest A2C's defaults but for the entropy bonus.
SensorimotorPointMaze-UMaze-v3: &a2c-maze
  n_timesteps: 40000
  policy: MultiInputPolicy
  n_envs: 4
  n_steps: 16
  gamma: 0.99
  ent_coef: 0.01
SensorimotorPointMaze-Medium-v3:
  <<: *a2c-maze
  n_timesteps: 100000
default:
  n_timesteps: 50000
  policy: MlpPolicy
