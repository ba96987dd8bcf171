# Tuning round 3 (results/tuning-eye/README.md): DQN and QR-DQN on china-16, 2 seeds, 100k,
# on r2's v8 (8 envs, an update of batch 128 every vec step):
# -n5: v8 with 5-step returns (n_steps 5: the terminal reward reaches 5 moves back per update);
# -n5-16: n5 with 16 envs and batch 256 (an update per 16 env steps: half n5's updates).
name: tune-eye-r3-value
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
  eye/china-16-n5:
    <<: *eye
    hyperparams:
      dqn: &n5 {n_envs: 8, train_freq: 1, batch_size: 128, n_steps: 5}
      qrdqn: *n5
  eye/china-16-n5-16:
    <<: *eye
    hyperparams:
      dqn: &n516 {n_envs: 16, train_freq: 1, batch_size: 256, n_steps: 5}
      qrdqn: *n516
