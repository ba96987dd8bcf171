# Tuning round 1 (results/tuning-eye/README.md): the policy-gradient learners on the three eye
# worlds at generous budgets, 2 seeds, to see where and when they become competent.
name: tune-eye-r1-policy
version: 1
seeds: 2
algorithms: [ppo, a2c, trpo]
families:
  policy: [ppo, a2c, trpo]
checkpoints: 10
measures: [graded_error, procrustes_error]
experiments:
  eye/china-16:
    env: RovingEye-v0
    env_kwargs: {action_type: discrete16}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 100000}
  eye/china-continuous:
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 100000}
  eye/ballistic:
    env: RovingEyeBallistic-v0
    env_kwargs: {}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 50000}
