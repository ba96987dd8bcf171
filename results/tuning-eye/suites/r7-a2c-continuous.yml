# Tuning round 7 (results/tuning-eye/README.md): A2C on china-continuous, 2 seeds, 100k. v3's
# setting (the RovingEye-v0 entry + normalize_advantage, no entropy bonus) was competent in 3
# of 5 seeds (results/suite-v3): one seed stayed at the start (normalised score 0 for 60k steps),
# one stalled at 0.79-0.87. Both look like noisy updates (128 samples an update, RMSprop), not
# a learning rate too small, so each variant keeps v3's settings and cuts the noise one way:
# -n32: 32 steps per env and update (512 samples an update, not 128);
# -e32: 32 envs x 8 steps (256 samples an update, twice the starts in each);
# -adam: Adam instead of SB3's RMSprop (use_rms_prop false; the optimizer PPO learns with here).
name: tune-eye-r7-a2c-continuous
version: 1
seeds: 2
algorithms: [a2c]
checkpoints: 10
measures: [graded_error, procrustes_error]
x-cont: &cont
  env: RovingEye-v0
  env_kwargs: {action_type: continuous}
  starts: 48
  quality: normalized_score
  competence: 0.9
  budget: {a2c: 100000}
experiments:
  eye/china-continuous-n32:
    <<: *cont
    hyperparams: {a2c: {normalize_advantage: true, ent_coef: 0.0, n_steps: 32}}
  eye/china-continuous-e32:
    <<: *cont
    hyperparams: {a2c: {normalize_advantage: true, ent_coef: 0.0, n_envs: 32}}
  eye/china-continuous-adam:
    <<: *cont
    hyperparams: {a2c: {normalize_advantage: true, ent_coef: 0.0, use_rms_prop: false}}
