# The geometry suite, version 5: v4 (its worlds, learners, budgets, levels, margin, rule and
# spacing check; its header below) with the landing check of the verdicts (issue 28:
# benchmarks.suite.reading.LANDING_CHECK). Declared on 2026-12-24, before any v5 result was
# seen. v5's trials have v4's definitions (the check is a rule of the report, no part of a
# trial's), so its rows are predicted to be v4's to the digit; on v4's rows the check would
# withhold none of the 10 verdicts of knowing more (diagnostics.md of results/suite-v4).
#
# v4's header: the geometry suite, version 4: v3 (its worlds, learners, levels, margin and rule;
# its header below) with the spacing check of the verdicts (issue 28), A2C tuned on the continuous eye
# worlds and a second learner on the Medium maze (issue 29). Declared on 2026-12-24, before any
# v4 result was seen.
#
# v3's header: the geometry suite, version 3: at matched quality, whose policies know more
# geometry, on which worlds? Format: docs/suite.md ("Reading at matched quality"). v3 is v2 read
# at declared quality levels instead of at a checkpoint (issue 28), with the RovingEye budgets
# raised so that the eye's learners become competent (issue 29: 100k steps, 50k on ballistic,
# with the hyperparameter entries of benchmarks/hyperparams/ tuned in results/tuning-eye/), the
# pose echo measured as a null model beside every learner's untrained policy (issue 33), and the
# Medium PointMaze. GridWorld and UMaze budgets are v2's.
name: geometry
version: 5
seeds: 5
# Learners; `smembed suite run --algos` may name any other registry name or package.module:Class.
algorithms: [lspi, dqn, qrdqn, ppo, a2c, trpo, sac, td3]
# Algorithm families share a training budget unless the algorithm has its own key (LSPI's budget
# is its number of samples).
families:
  lspi: [lspi]
  value: [dqn, qrdqn]
  policy: [ppo, a2c, trpo]
  offpolicy: [sac, td3]
# Kept for the shape of the rows (the reading below decides where runs are embedded).
checkpoints: 10
# Error columns of the embedding report that are scored; the first is the geometry score's.
measures: [graded_error, procrustes_error]
# The optimal-policy band: optimal policies with random tie-breaks, on the same starts.
band: {policies: 20}
# Every run is read where its quality first reaches each level (declared before the run):
# competence, the primary level, is v1/v2's threshold 0.9; full is perfect quality (1.0; the
# eye's normalised score tops out near 0.95-0.97, so the eye experiments declare 0.95); below
# is 0.8, a level every learner passes on the way to competence, where the geometry is still
# rising (issue 28's table: SPL 0.8-0.9 is where the grids' geometry is furthest from its top)
# and the eye, saturated at competence, may still separate learners.
#
# v4: a verdict of knowing more must also be the verdict on the reads with every other snapshot
# (benchmarks.suite.reading.SPACING_RULE): in v3, 4 of 15 verdicts over every experiment
# appeared or vanished on that re-read (none turned), so they depended on how densely the
# policies were kept.
#
# v5: a verdict of knowing more must clear the margin after the most that the reading's own
# dependence on where a snapshot landed (the within-run test, LANDING_RULE) could have added to
# it (benchmarks.suite.reading.LANDING_CHECK).
reading:
  levels: {below: 0.8, competence: 0.9, full: 1.0}
  primary: competence
  snapshots: 100
  coarse: 10
  spacing_check: true
  landing_check: true
# A difference counts only above the margin: the widest of the optimal-policy band, the oracle
# on fresh draws of starts, and the floor.
margin: {floor: 0.01, fresh_starts: 5}
# What --quick runs: the cheapest experiments, learners and seeds, at full budgets (about 3-4
# CPU-minutes).
quick:
  experiments: [grid/open, grid/four-rooms, eye/ballistic]
  algorithms: [lspi, ppo, a2c]
  seeds: 2
  budget_scale: 1.0
experiments:
  grid/open:
    description: 10 x 10, no walls, goal in a corner
    env: GridWorld-v0
    env_kwargs: {layout: open}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 4000, value: 15000, ppo: 12000, a2c: 12000, trpo: 14000}
  grid/four-rooms:
    description: Sutton, Precup & Singh's four rooms (11 x 11)
    env: GridWorld-v0
    env_kwargs: {layout: four-rooms}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 6000, dqn: 15000, qrdqn: 25000, ppo: 16000, a2c: 15000, trpo: 20000}
  grid/barrier:
    description: a wall between cells adjacent in the world (the paper's Figure 2)
    env: GridWorld-v0
    env_kwargs: {layout: barrier}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 4000, value: 15000, ppo: 20000, a2c: 15000, trpo: 24000}
  grid/u-maze:
    description: a U-shaped corridor
    env: GridWorld-v0
    env_kwargs: {layout: u-maze}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 4000, dqn: 20000, qrdqn: 15000, ppo: 20000, a2c: 15000, trpo: 24000}
    # DQN stalled at SPL 0.55 in 1 of 3 seeds with 15k steps and 30 % exploration; with 20k,
    # 50 % exploration and batch 64 it reached 1.0 in 3 of 3.
    hyperparams:
      dqn: {exploration_fraction: 0.5, batch_size: 64}
  grid/open-8:
    description: the open grid with 8 moves (diagonals)
    env: GridWorld-v0
    env_kwargs: {layout: open, n_actions: 8}
    starts: all
    quality: optimality
    competence: 0.9
    budget: {lspi: 8000, value: 15000, ppo: 12000, a2c: 12000, trpo: 20000}
  eye/china-16:
    description: RovingEye on china.jpg, 16 discrete moves
    env: RovingEye-v0
    env_kwargs: {action_type: discrete16}
    starts: 48
    quality: normalized_score
    competence: 0.9
    levels: {full: 0.95}
    # 100k steps (v2: 16k): in tuning (2 seeds a learner, results/tuning-eye/) DQN, QR-DQN,
    # PPO and TRPO first reached 0.9 at 40-90k; A2C with learning rate 1e-3 in 2 of 2 (7 of 10
    # over all its china-16 variants: expect some seeds to fail).
    budget: {value: 100000, policy: 100000}
    hyperparams:
      a2c: {learning_rate: 0.001}
    skip:
      lspi: LSPI's tabular and RBF features do not scale to 784-pixel eye observations
  eye/china-continuous:
    description: RovingEye on china.jpg, continuous moves of up to 5 px per coordinate
    env: RovingEye-v0
    env_kwargs: {action_type: continuous}
    starts: 48
    quality: normalized_score
    competence: 0.9
    levels: {full: 0.95}
    # PPO and TRPO first at 0.9 at 30-90k in tuning; A2C with these settings in 3 of 4 seeds
    # (over two poolings of the eye; 5 of 12 over all its continuous variants).
    # v4: A2C also with 32 steps per env and update (512 samples, not 128): competent in 4 of 5
    # seeds (seeds 0-4) and 8 of 10 (0-9) within 100k, v3's settings 3 of 5
    # (results/tuning-eye/README.md, "A2C after v3": r7, r9, r11).
    budget: {policy: 100000}
    hyperparams:
      a2c: {normalize_advantage: true, ent_coef: 0.0, n_steps: 32}
    skip:
      sac: &eye-offpolicy not in v4's CPU budget (a gradient step per env step); SAC and TD3 run on the mazes
      td3: *eye-offpolicy
  eye/ballistic:
    description: RovingEye on china.jpg, one jump per episode
    env: RovingEyeBallistic-v0
    env_kwargs: {}
    starts: 48
    quality: normalized_score
    competence: 0.9
    levels: {full: 0.95}
    # PPO first at 0.9 at 17k, TRPO at 25k (both seeds by 30k; tuned at 100k) in tuning; A2C at
    # 70k in 1 of 2 seeds, hence its 100k. Normalised score 0.9 here is an average miss of about
    # 13 px (2.7 goal radii): success stayed at 0.02-0.40 (results/tuning-eye/README.md).
    # v4: A2C with Adam instead of SB3's RMSprop: competent in 5 of 5 seeds and 10 of 10
    # within 100k (first at 70-100k), RMSprop at 1e-3 (v3) 3 of 5 ("A2C after v3": r8, r10, r11).
    budget: {policy: 50000, a2c: 100000}
    hyperparams:
      a2c: {learning_rate: 0.001, use_rms_prop: false}
    skip:
      sac: *eye-offpolicy
      td3: *eye-offpolicy
  maze/point-umaze:
    description: gymnasium-robotics' PointMaze UMaze (MuJoCo), 2-D forces to a goal at an end of the U
    env: SensorimotorPointMaze-UMaze-v3
    starts: 35
    quality: success_rate
    competence: 0.9
    # Budgets: SAC reached success 1.0 over 35 starts at 12k steps (2 seeds), TD3 at 18k (1
    # seed), PPO at 15k (1 seed), with benchmarks/hyperparams/ (results/tuning-maze/README.md);
    # A2C and TRPO take PPO's budget untuned. DQN, QR-DQN and LSPI cannot act in 2-D forces.
    budget: {offpolicy: 20000, policy: 40000}
  maze/point-medium:
    description: gymnasium-robotics' PointMaze Medium (MuJoCo), 8 x 8 cells with inner walls
    env: SensorimotorPointMaze-Medium-v3
    starts: 50
    quality: success_rate
    competence: 0.9
    # PPO with 300k steps reached success 1.0 in 2 of 3 seeds (0.62 in the third) at about
    # 170 s a trial; SAC reached it in 3 of 3 by 70k steps but at 940-1220 s a trial for 100k
    # (results/null-models/learners.csv): more than the whole maze budget of v3's default run.
    # v4: SAC with 4 envs and one gradient step per 4 env steps (its entry takes one per env
    # step): competent in 5 of 5 seeds in results/tuning-medium/ (150k, first at 60-75k, success
    # 1.00 from 90k on), 250-330 s a 100k trial at load ~3. TD3 with the same change needed
    # 105-120k in 2 of 2 seeds: not enough evidence for 4 of 5, and 150k more CPU than v4 has.
    budget: {ppo: 300000, sac: 100000}
    hyperparams:
      sac: {n_envs: 4, gradient_steps: 1}
    skip:
      td3: not in v4's CPU budget (with SAC's change it first reached success 0.9 at 105-120k in 2 of 2 seeds, results/tuning-medium)
      a2c: &medium-untuned not tuned on the Medium maze; PPO's 300k steps would cost another 15 CPU-minutes
      trpo: *medium-untuned
