# Tuning round 6 (results/tuning-eye/README.md): A2C on ballistic with the eye pooled 4 x 4
# (r4: 70k / never with learning rate 1e-3), 2 seeds, 100k:
# -na: learning rate 1e-3 and normalize_advantage;
# -n32: learning rate 1e-3 and 32 steps per env and update (512 samples an update, not 128);
# -lr2: learning rate 2e-3.
name: tune-eye-r6-a2c-ballistic
version: 1
seeds: 2
algorithms: [a2c]
checkpoints: 10
measures: [graded_error, procrustes_error]
x-ball: &ball
  env: RovingEyeBallistic-v0
  env_kwargs: {}
  starts: 48
  quality: normalized_score
  competence: 0.9
  budget: {a2c: 100000}
experiments:
  eye/ballistic-na:
    <<: *ball
    hyperparams: {a2c: {learning_rate: 0.001, normalize_advantage: true}}
  eye/ballistic-n32:
    <<: *ball
    hyperparams: {a2c: {learning_rate: 0.001, n_steps: 32}}
  eye/ballistic-lr2:
    <<: *ball
    hyperparams: {a2c: {learning_rate: 0.002}}
