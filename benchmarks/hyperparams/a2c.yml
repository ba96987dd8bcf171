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
# The entry is china-16's and china-continuous's (entries are keyed by env id); each experiment's
# suite `hyperparams` adds its own. china-continuous needs normalize_advantage true, ent_coef 0
# and n_steps 32 (512 samples an update): competent (normalised score 0.9) in 4 of 5 seeds and 8
# of 10 within 100k, 12-18 s a trial; v3's settings without n_steps 32 in 3 of 5
# (results/tuning-eye/README.md, "A2C after v3": r7, r9, r11).
RovingEye-v0:
  n_timesteps: 16000
  policy: MlpPolicy
  n_envs: 16
  n_steps: 8
  gamma: 0.9
  ent_coef: 0.01
  policy_kwargs: "dict(net_arch=[128, 128], features_extractor_class=PooledEyeExtractor)"
# RovingEyeBallistic-v0: PPO's 16 envs, pooled eye and initial spread (ppo.yml); tuned for v3
# (results/tuning-eye/README.md). geometry-v4 trains A2C here with learning rate 1e-3 and Adam
# instead of SB3's RMSprop (`use_rms_prop: false`, in the suite file, so that v3's trials stay
# what they ran): competent in 5 of 5 seeds and 10 of 10 within 100k (first at 70-100k), RMSprop
# at 1e-3 (v3) in 3 of 5 ("A2C after v3": r8, r10, r11).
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
