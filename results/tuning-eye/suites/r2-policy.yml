# Tuning round 2 (results/tuning-eye/README.md): one change per learner against r1's entries,
# china-16 and china-continuous, 2 seeds, 100k. The experiments are r1's worlds; each carries
# one variant per learner (its hyperparams):
# -A: PPO 5 epochs instead of 10 (speed); A2C learning rate 1e-3 (china-16) or no entropy
#     bonus (continuous: the bonus widens the Gaussian); TRPO target_kl 0.02 instead of 0.01;
# -B: PPO 5 epochs and learning rate 1e-3; A2C normalize_advantage; TRPO 5 critic updates
#     instead of 10 (speed).
name: tune-eye-r2-policy
version: 1
seeds: 2
algorithms: [ppo, a2c, trpo]
families:
  policy: [ppo, a2c, trpo]
checkpoints: 10
measures: [graded_error, procrustes_error]
x-16: &c16
  env: RovingEye-v0
  env_kwargs: {action_type: discrete16}
  starts: 48
  quality: normalized_score
  competence: 0.9
  budget: {policy: 100000}
x-cont: &cont
  env: RovingEye-v0
  env_kwargs: {action_type: continuous}
  starts: 48
  quality: normalized_score
  competence: 0.9
  budget: {policy: 100000}
experiments:
  eye/china-16-A:
    <<: *c16
    hyperparams:
      ppo: {n_epochs: 5}
      a2c: {learning_rate: 0.001}
      trpo: {target_kl: 0.02}
  eye/china-16-B:
    <<: *c16
    hyperparams:
      ppo: {n_epochs: 5, learning_rate: 0.001}
      a2c: {normalize_advantage: true}
      trpo: {n_critic_updates: 5}
  eye/china-continuous-A:
    <<: *cont
    hyperparams:
      ppo: {n_epochs: 5}
      a2c: {ent_coef: 0.0}
      trpo: {target_kl: 0.02}
  eye/china-continuous-B:
    <<: *cont
    hyperparams:
      ppo: {n_epochs: 5, learning_rate: 0.001}
      a2c: {normalize_advantage: true}
      trpo: {n_critic_updates: 5}
