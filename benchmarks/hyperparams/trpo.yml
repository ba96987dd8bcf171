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
