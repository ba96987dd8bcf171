# Tuning round 3 (results/tuning-eye/README.md): the learners that r2 left short or slow, 2
# seeds. Against r1's entries (per experiment, its hyperparams; the others skipped):
# -C: TRPO target_kl 0.02 (r2's best) and sub_sampling_factor 4 (the trust-region step on a
#     quarter of the rollout: speed); A2C (continuous) learning rate 1e-3 and
#     normalize_advantage (r2's best on china-16 and on continuous);
# -D: A2C (continuous) normalize_advantage, no entropy bonus;
# ballistic-C at 100k: A2C learning rate 1e-3 and TRPO as -C, to see whether they pass 0.9.
name: tune-eye-r3-policy
version: 1
seeds: 2
algorithms: [ppo, a2c, trpo]
families:
  policy: [ppo, a2c, trpo]
checkpoints: 10
measures: [graded_error, procrustes_error]
x-skip: &tuned not tuned in this round
experiments:
  eye/china-16-C:
    env: RovingEye-v0
    env_kwargs: {action_type: discrete16}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 100000}
    hyperparams:
      trpo: &trpoC {target_kl: 0.02, sub_sampling_factor: 4}
    skip: {ppo: *tuned, a2c: *tuned}
  eye/china-continuous-C:
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 100000}
    hyperparams:
      trpo: *trpoC
      a2c: {learning_rate: 0.001, normalize_advantage: true}
    skip: {ppo: *tuned}
  eye/china-continuous-D:
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 100000}
    hyperparams:
      a2c: {normalize_advantage: true, ent_coef: 0.0}
    skip: {ppo: *tuned, trpo: *tuned}
  eye/ballistic-C:
    env: RovingEyeBallistic-v0
    env_kwargs: {}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 100000}
    hyperparams:
      trpo: *trpoC
      a2c: {learning_rate: 0.001}
    skip: {ppo: *tuned}
