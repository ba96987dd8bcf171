# Tuning round 4 (results/tuning-eye/README.md): china-16 and china-continuous with the eye
# pooled 4 x 4 (49 features) instead of 2 x 2 in every RovingEye-v0 entry (edited for this run:
# the suite's hyperparams cannot name a feature extractor class), each learner with its best
# variant so far: PPO 5 epochs and learning rate 1e-3 (r2 -B); A2C learning rate 1e-3
# (china-16, r2 -A) or normalize_advantage without entropy bonus (continuous, r3 -D); TRPO
# target_kl 0.02 (r2 -A); DQN and QR-DQN 16 envs, batch 256 per vec step, 5-step returns
# (r3 -n5-16). 2 seeds, 100k.
name: tune-eye-r4-eye
version: 1
seeds: 2
algorithms: [dqn, qrdqn, ppo, a2c, trpo]
families:
  value: [dqn, qrdqn]
  policy: [ppo, a2c, trpo]
checkpoints: 10
measures: [graded_error, procrustes_error]
x-ppo: &ppo {n_epochs: 5, learning_rate: 0.001}
x-trpo: &trpo {target_kl: 0.02}
x-value: &value {n_envs: 16, train_freq: 1, batch_size: 256, n_steps: 5}
experiments:
  eye/china-16-pool4:
    env: RovingEye-v0
    env_kwargs: {action_type: discrete16}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {value: 100000, policy: 100000}
    hyperparams:
      ppo: *ppo
      a2c: {learning_rate: 0.001}
      trpo: *trpo
      dqn: *value
      qrdqn: *value
  eye/china-continuous-pool4:
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    starts: 48
    quality: normalized_score
    competence: 0.9
    budget: {policy: 100000}
    hyperparams:
      ppo: *ppo
      a2c: {normalize_advantage: true, ent_coef: 0.0}
      trpo: *trpo
