# Tuning round 4 (results/tuning-eye/README.md): ballistic with the eye pooled 4 x 4 (49
# features; SAC's eye entries' choice) instead of 2 x 2, in the entries' policy_kwargs (edited
# for this run: the suite's hyperparams cannot name a feature extractor class). PPO as its entry
# (50k), A2C learning rate 1e-3 and TRPO target_kl 0.02 (r2/r3's best) at 100k. 2 seeds.
name: tune-eye-r4-ballistic
version: 1
seeds: 2
algorithms: [ppo, a2c, trpo]
families:
  policy: [ppo, a2c, trpo]
checkpoints: 10
measures: [graded_error, procrustes_error]
experiments:
  eye/ballistic-pool4:
    env: RovingEyeBallistic-v0
    env_kwargs: {}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {ppo: 50000, policy: 100000}
    hyperparams:
      a2c: {learning_rate: 0.001}
      trpo: {target_kl: 0.02}
