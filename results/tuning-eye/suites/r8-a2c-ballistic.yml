# Tuning round 8 (results/tuning-eye/README.md): A2C on ballistic (the entry: 16 envs x 8 steps,
# eye 4 x 4, log_std_init -2), 2 seeds. r6 left no variant at 2/2: every run rose slowly to a
# plateau of 0.86-0.92 by 100k (2e-3 collapsed in one seed, 32 steps learned slower), as v3's
# learning rate 1e-3 did (3 of 5). So more steps, or a step size that shrinks near the end:
# -lr150, -na150: v3's 1e-3, and 1e-3 with normalize_advantage (r6's best), at 150k;
# -lin: a learning rate falling linearly from 2e-3 to 0 over 100k (the zoo's lin_ schedule);
# -adam: 1e-3 with Adam instead of RMSprop, 100k.
name: tune-eye-r8-a2c-ballistic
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
  eye/ballistic-lr150:
    <<: *ball
    budget: {a2c: 150000}
    hyperparams: {a2c: {learning_rate: 0.001}}
  eye/ballistic-na150:
    <<: *ball
    budget: {a2c: 150000}
    hyperparams: {a2c: {learning_rate: 0.001, normalize_advantage: true}}
  eye/ballistic-lin:
    <<: *ball
    hyperparams: {a2c: {learning_rate: lin_0.002}}
  eye/ballistic-adam:
    <<: *ball
    hyperparams: {a2c: {learning_rate: 0.001, use_rms_prop: false}}
