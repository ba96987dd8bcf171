# rl-baselines3-zoo format (sb3-contrib's TRPO). GridWorld-v0: the zoo's CartPole-v1 entry
# (n_critic_updates 20, cg_damping 1e-3, learning_rate 1e-3: the critic's) with PPO's GridWorld
# rollout (4 envs x 256 steps) and gamma 0.95.
GridWorld-v0:
  n_timesteps: 20000
  policy: MlpPolicy
  n_envs: 4
  n_steps: 256
  batch_size: 256
  n_critic_updates: 20
  cg_damping: 0.001
  learning_rate: 0.001
  gae_lambda: 0.95
  gamma: 0.95
# RovingEye-v0: PPO's 16 envs x 128 steps and pooled eye (ppo.yml); gamma 0.9 is the env's
# score_discount; target_kl 0.02 instead of 0.01; tuned for v3 (results/tuning-eye/README.md).
RovingEye-v0:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 16
  n_steps: 128
  batch_size: 512
  target_kl: 0.02
  gamma: 0.9
  policy_kwargs: "dict(net_arch=[128, 128], features_extractor_class=PooledEyeExtractor)"
# RovingEyeBallistic-v0: PPO's entry (ppo.yml), the eye pooled 4 x 4, target_kl 0.02; tuned for v3 (results/tuning-eye/README.md).
RovingEyeBallistic-v0:
  n_timesteps: 50000
  policy: MlpPolicy
  n_envs: 16
  n_steps: 64
  batch_size: 256
  target_kl: 0.02
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-2, features_extractor_class=PooledEyeExtractor, features_extractor_kwargs=dict(pool=4))"
# SensorimotorPointMaze-* (the maze extra): MultiInputPolicy for the env's Dict observation,
# and PPO's maze rollout (4 envs x 512 steps, batch 256, gamma 0.99).
SensorimotorPointMaze-UMaze-v3: &trpo-maze
  n_timesteps: 40000
  policy: MultiInputPolicy
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_critic_updates: 20
  cg_damping: 0.001
  learning_rate: 0.001
  gae_lambda: 0.95
  gamma: 0.99
SensorimotorPointMaze-Medium-v3:
  <<: *trpo-maze
  n_timesteps: 100000
default:
  n_timesteps: 50000
  policy: MlpPolicy
