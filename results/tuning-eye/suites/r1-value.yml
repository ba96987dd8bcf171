# Tuning round 1 (results/tuning-eye/README.md): the value learners on china-16
# at a generous budget, 2 seeds, to see where and when they become competent.
name: tune-eye-r1-value
version: 1
seeds: 2
algorithms: [dqn, qrdqn]
families:
  value: [dqn, qrdqn]
checkpoints: 10
measures: [graded_error, procrustes_error]
experiments:
  eye/china-16:
    env: RovingEye-v0
    env_kwargs: {action_type: discrete16}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {value: 100000}
