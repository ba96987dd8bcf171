# Tuning round 11 (results/tuning-eye/README.md): the chosen A2C variants on 10 seeds, 100k.
# Training is deterministic per seed (r7's seeds 0 and 1 came out identical in r9), so seeds 0-4
# repeat r9/r10 and seeds 5-9 are the ones no choice was made on: a check of the 4-of-5 against
# the selection on seeds 0-1. -n32-adam: continuous's n32 with Adam as well (r8's change on
# ballistic), the alternative if n32 alone holds at 4 of 5 only.
name: tune-eye-r11-a2c-seeds10
version: 1
seeds: 10
algorithms: [a2c]
checkpoints: 10
measures: [graded_error, procrustes_error]
x-eye: &eye
  starts: 48
  quality: normalized_score
  competence: 0.9
  budget: {a2c: 100000}
experiments:
  eye/ballistic-adam:
    <<: *eye
    env: RovingEyeBallistic-v0
    env_kwargs: {}
    hyperparams: {a2c: {learning_rate: 0.001, use_rms_prop: false}}
  eye/china-continuous-n32:
    <<: *eye
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    hyperparams: {a2c: {normalize_advantage: true, ent_coef: 0.0, n_steps: 32}}
  eye/china-continuous-n32-adam:
    <<: *eye
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    hyperparams: {a2c: {normalize_advantage: true, ent_coef: 0.0, n_steps: 32, use_rms_prop: false}}
