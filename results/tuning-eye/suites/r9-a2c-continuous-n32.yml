# Tuning round 9 (results/tuning-eye/README.md): r7's best A2C variant on china-continuous
# (v3's normalize_advantage and no entropy bonus, with 32 steps per env and update: 2/2, first
# at 30k and 80k) on 5 seeds, 100k: the test of "competent in at least 4 of 5".
name: tune-eye-r9-a2c-continuous-n32
version: 1
seeds: 5
algorithms: [a2c]
checkpoints: 10
measures: [graded_error, procrustes_error]
experiments:
  eye/china-continuous-n32:
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {a2c: 100000}
    hyperparams: {a2c: {normalize_advantage: true, ent_coef: 0.0, n_steps: 32}}
