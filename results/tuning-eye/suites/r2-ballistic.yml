# Tuning round 2 (results/tuning-eye/README.md): one change per learner against r1's entries,
# ballistic, 2 seeds, 50k. Each experiment carries one variant per learner (its hyperparams):
# -A: PPO 5 epochs instead of 10 (speed); A2C learning rate 1e-3; TRPO target_kl 0.02;
# -B: PPO 5 epochs, learning rate 2e-3; A2C normalize_advantage; TRPO target_kl 0.05.
name: tune-eye-r2-ballistic
version: 1
seeds: 2
algorithms: [ppo, a2c, trpo]
families:
  policy: [ppo, a2c, trpo]
checkpoints: 10
measures: [graded_error, procrustes_error]
x-ball: &ball
  env: RovingEyeBallistic-v0
  env_kwargs: {}
  starts: 48
  quality: normalized_score
  competence: 0.9
  budget: {policy: 50000}
experiments:
  eye/ballistic-A:
    <<: *ball
    hyperparams:
      ppo: {n_epochs: 5}
      a2c: {learning_rate: 0.001}
      trpo: {target_kl: 0.02}
  eye/ballistic-B:
    <<: *ball
    hyperparams:
      ppo: {n_epochs: 5, learning_rate: 0.002}
      a2c: {normalize_advantage: true}
      trpo: {target_kl: 0.05}
