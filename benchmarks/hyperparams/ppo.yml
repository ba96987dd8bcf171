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
# RovingEye-v0 (16 moves; the continuous moves use the same entry): PooledEyeExtractor
# standardises each eye and pools it to 14 x 14 (on the raw 784 pixels the same settings reached
# the goal from 88-100 % of the starts in 3 seeds; with it, from all of them in 5 of 5); gamma
# 0.9 is the env's score_discount, so the return is the score. 5 epochs at learning rate 1e-3
# (the zoo's 10 at 3e-4 before): first at normalised score 0.9 at 40k steps instead of 40-60k,
# in half the time (results/tuning-eye/README.md).
RovingEye-v0:
  n_timesteps: 70000
  policy: MlpPolicy
  n_envs: 16
  n_steps: 128
  batch_size: 512
  n_epochs: 5
  learning_rate: 0.001
  ent_coef: 0.01
  gamma: 0.9
  policy_kwargs: "dict(net_arch=[128, 128], features_extractor_class=PooledEyeExtractor)"
# RovingEyeBallistic-v0 (one jump per episode: a contextual bandit): the jump's initial spread
# (log_std_init -2, about 40 px) is what makes it learn; the default (std 1, the whole image)
# drowns the reward in noise. About 15-25 s.
RovingEyeBallistic-v0:
  n_timesteps: 50000
  policy: MlpPolicy
  n_envs: 16
  n_steps: 64
  batch_size: 256
  learning_rate: 0.001
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-2, features_extractor_class=PooledEyeExtractor, features_extractor_kwargs=dict(pool=4))"
# SensorimotorPointMaze-UMaze-v3 (the maze extra): the env's own sparse reward and its Dict
# observation (MultiInputPolicy). On-policy learners are said to struggle here; with 4 envs x 512
# steps PPO first reached success 1.0 at 15k steps and held it from 36k on (seed 0,
# results/tuning-maze/README.md); 40k is the geometry suite's budget.
SensorimotorPointMaze-UMaze-v3:
  n_timesteps: 40000
  policy: MultiInputPolicy
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.99
  ent_coef: 0.01
  policy_kwargs: "dict(net_arch=[64, 64])"
# SensorimotorPointMaze-Medium-v3: 300k steps reached success 1.0 in 2 of 3 seeds (0.62 in the
# third) at about 170 s a trial (results/null-models/learners.csv); geometry-v3's budget.
SensorimotorPointMaze-Medium-v3:
  n_timesteps: 300000
  policy: MultiInputPolicy
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.99
  ent_coef: 0.01
  policy_kwargs: "dict(net_arch=[64, 64])"
default:
  n_timesteps: 50000
  policy: MlpPolicy
