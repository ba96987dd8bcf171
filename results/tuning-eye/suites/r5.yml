# Tuning round 5 (results/tuning-eye/README.md): the eye pooled 2 x 2 again in RovingEye-v0
# (r4: 4 x 4 helped no learner on the walk worlds). 2 seeds, 100k.
# - value-b128: DQN and QR-DQN as r3 -n5-16 with batch 128 instead of 256 (an update costs
#   about 3.4 ms instead of 5.7 for DQN, 5.1 instead of 9.7 for QR-DQN);
# - value-b128-lr: the same with learning rate 1e-3;
# - a2c-na: A2C on china-16 with the continuous world's best variant (r3 -D: normalize_advantage,
#   no entropy bonus), to see whether one entry serves both.
name: tune-eye-r5
version: 1
seeds: 2
algorithms: [dqn, qrdqn, a2c]
families:
  value: [dqn, qrdqn]
  policy: [a2c]
checkpoints: 10
measures: [graded_error, procrustes_error]
x-skip: &tuned not tuned in this round
x-eye: &eye
  env: RovingEye-v0
  env_kwargs: {action_type: discrete16}
  starts: 48
  quality: normalized_score
  competence: 0.9
  budget: {value: 100000, policy: 100000}
experiments:
  eye/china-16-value-b128:
    <<: *eye
    hyperparams:
      dqn: &b128 {n_envs: 16, train_freq: 1, batch_size: 128, n_steps: 5}
      qrdqn: *b128
    skip: {a2c: *tuned}
  eye/china-16-value-b128-lr:
    <<: *eye
    hyperparams:
      dqn: &b128lr {n_envs: 16, train_freq: 1, batch_size: 128, n_steps: 5, learning_rate: 0.001}
      qrdqn: *b128lr
    skip: {a2c: *tuned}
  eye/china-16-a2c-na:
    <<: *eye
    hyperparams:
      a2c: {normalize_advantage: true, ent_coef: 0.0}
    skip: {dqn: *tuned, qrdqn: *tuned}
