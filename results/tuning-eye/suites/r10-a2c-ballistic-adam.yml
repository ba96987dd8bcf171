# Tuning round 10 (results/tuning-eye/README.md): r8's best A2C variant on ballistic (the entry
# with learning rate 1e-3 and Adam instead of RMSprop: 2/2, first at 70k and 90k) on 5 seeds,
# 100k: the test of "competent in at least 4 of 5".
name: tune-eye-r10-a2c-ballistic-adam
version: 1
seeds: 5
algorithms: [a2c]
checkpoints: 10
measures: [graded_error, procrustes_error]
experiments:
  eye/ballistic-adam:
    env: RovingEyeBallistic-v0
    env_kwargs: {}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {a2c: 100000}
    hyperparams: {a2c: {learning_rate: 0.001, use_rms_prop: false}}
