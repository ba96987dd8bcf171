# Tuning round 2 (results/tuning-eye/README.md): DQN and QR-DQN on china-16, 2 seeds, 100k.
# Each experiment is china-16 with one variant of the r1 entries (its hyperparams):
# v8: 8 envs, an update every vec step (1 per 8 env steps) of batch 128 (the same samples per
#     env step as r1's 1 env, train_freq 4, batch 64), so a third of r1's updates;
# v8-lr: v8 with learning rate 1e-3.
name: tune-eye-r2-value
version: 1
seeds: 2
algorithms: [dqn, qrdqn]
families:
  value: [dqn, qrdqn]
checkpoints: 10
measures: [graded_error, procrustes_error]
x-eye: &eye
  env: RovingEye-v0
  env_kwargs: {action_type: discrete16}
  starts: 48
  quality: normalized_score
  competence: 0.9
  budget: {value: 100000}
experiments:
  eye/china-16-v8:
    <<: *eye
    hyperparams:
      dqn: &v8 {n_envs: 8, train_freq: 1, batch_size: 128}
      qrdqn: *v8
  eye/china-16-v8-lr:
    <<: *eye
    hyperparams:
      dqn: &v8lr {n_envs: 8, train_freq: 1, batch_size: 128, learning_rate: 0.001}
      qrdqn: *v8lr
