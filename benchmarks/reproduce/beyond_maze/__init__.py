"""Beyond the paper on a continuous maze: gymnasium-robotics' PointMaze (the maze extra).

The world navigation researchers train on: a ball pushed by 2-D forces through a maze to one
goal (:func:`embedding.recipes.point_maze`). The maze is ``--layout`` (:func:`resolve_maze`):
``umaze`` (the default: ``SensorimotorPointMaze-UMaze-v3``, the goal at an end of the U),
``medium`` (``SensorimotorPointMaze-Medium-v3``), or the path of a text file of rows in the
GridWorld layout format (``#`` wall, ``.`` free, ``G`` goal; :func:`envs.layouts.parse_layout`
checks it), which becomes the ``maze_map`` of ``SensorimotorPointMaze-UMaze-v3`` (a wall border
added if the rows have none), its ``goal_cell`` the ``G``, and its step limit
:data:`STEPS_PER_CELL` per cell of the longest shortest path (at least the UMaze's 300). Per
seed, on one set of starts (uniform over the free cells, at rest; the callback's own draw for
that seed):

1. the references, each measured once through the callback
   (:class:`~embedding.callback.SensorimotorEmbeddingCallback`): the waypoint oracle
   (:class:`agents.scripted.WaypointOraclePolicy`, which reads the true state), the random
   walk (the scale's anchor), and :data:`ECHO_DRAWS` *pose echoes*
   (:class:`embedding.nulls.PoseEchoPolicy`, draw ``d`` seeded ``1000 * seed + d``: a fixed
   random smooth map from the observation to a force, no goal knowledge);
2. SAC, TD3 and PPO trained through :func:`benchmarks.train.prepare` with the entry of
   ``benchmarks/hyperparams/{sac,td3,ppo}.yml`` for the env id, its ``n_timesteps`` the budget
   (the geometry suite's; read when the run starts, a made-up maze takes the UMaze id's), whose
   callback measures them at :data:`LEARNER_CHECKPOINTS` evenly spaced checkpoints on the same
   starts, the first at timestep 0: that checkpoint, the freshly built network before any
   update, is the learner's *untrained* policy (``untrained SAC``, ...), a null model;
   ``--quick``: :data:`QUICK_BUDGET` steps and :data:`QUICK_HYPERPARAMS`;
3. the geometric reference: Isomap (scikit-learn, 10 neighbours) on the true start positions,
   the goal and a dense grid of free positions, whose graph distances follow the free space
   around the walls (:func:`geodesic_reference`). Its 2-D layout is the
   *geodesic layout* (the U unrolled), as Figure 2 compares maps with the walls' geometry.

Each embedding (the paper's DTW over the force sequences, 2-D classical MDS) is scored by the
paper's Procrustes error against the true positions and by the graded error, and by Procrustes
against the geodesic layout; the Spearman correlation of its pairwise distances with the
geodesic and with the straight-line distances says which geometry it keeps.

**Null models** (issue 33, ``results/null-models/``): policies that know nothing about the
task, measured on the same starts as the oracle: each learner's untrained policy and the pose
echoes. On the PointMaze a deterministic network's force is a smooth function of the observed
pose, so nearby starts give alike force sequences whatever the policy knows, and an untrained
network embeds the maze better than the oracle there. The random walk is not a null model
here but the scale's anchor. The *strongest null* of a seed, by a measure, is the null model
with the lowest error on that seed's starts.

**The verdicts, declared on 2026-12-23 before any run with the null models** (the verdicts
until then were judged against the random walk only; they are kept, as the second one below):

- the embedding *recovers the maze better than any null model* (by the paper's error and,
  separately, by the graded one) if, in every seed, the oracle's error and the final error of
  every learner competent at its end (final success rate >= :data:`COMPETENCE`) are below the
  strongest null's. Where it does not hold, the summary says that the measure cannot credit
  knowledge of the maze on this world, and no "recovers the maze" is drawn from it;
- it *recovers the maze better than the random walk* if the oracle's error is below the random
  walk's in every seed and ``1 - E_oracle / E_random >= 0.5`` on the seeds' mean
  (:data:`RECOVERS_SCALE`; the suite's scale: 0 is the random walk, 1 a perfect map), by the
  paper's error and, separately, by the graded one;
- it *follows the walls better than any null model* if, in every seed, the oracle's embedding
  is closer (Procrustes) to the geodesic layout than to the true positions, and its error
  against the geodesic layout is below every null model's error against the geodesic layout.
  The first half alone (*follows the walls*, the verdict until then) is reported beside it.

Tables: every policy (the references, the nulls, the learners at their end) with its errors,
``1 - E/E_random`` and ``1 - E/E_null`` (anchored at the strongest nulls by the paper's error:
the mean over seeds of each seed's strongest null); per seed, the oracle, the worst competent
learner and the strongest null. A learner is competent where its
success rate reaches :data:`COMPETENCE`; one that does not within its budget is reported as such.
Both mazes run: ``--layout umaze`` (the default) and ``--layout medium``.

Files (in ``results/beyond-maze``, or ``results/beyond-maze--<layout>`` off the default; every
CSV row names its ``world``): ``beyond-maze.png`` (seed 0; top row: the maze to scale with the
starts coloured by geodesic distance to the goal, the geodesic layout, the oracle's and the random
walk's embeddings; middle row: each learner's final embedding; bottom row: each learner's
untrained embedding and the first pose echo's; embeddings aligned on the true
positions, each panel's error in its title); ``beyond-maze.csv`` (policy, seed: the errors,
success, correlations; the nulls' rows are ``untrained <algo>`` and ``pose echo <d>``, their
``kind`` ``null``); ``beyond-maze_checkpoints.csv`` (learner, seed, checkpoint);
``beyond-maze_speed.csv`` (rollout steps/s of the measurement against plain stepping, timed in
this run: a line of the output, not a timed benchmark; ``smembed bench maze`` is that).
"""

from smembed.benchmarks.reproduce._maze import (
    CUSTOM_ID,
    MAZES,
    MIN_TIME_LIMIT,
    STEPS_PER_CELL,
    resolve_maze,
)
from smembed.benchmarks.reproduce.beyond_maze.analysis import (
    ALGOS,
    CLAIM,
    DECLARED,
    ECHO_DRAWS,
    ECHOES,
    LEARNER_CHECKPOINTS,
    QUICK_BUDGET,
    REFERENCES,
    UNTRAINED,
    against_nulls,
    is_null,
    verdicts,
)
from smembed.benchmarks.reproduce.beyond_maze.run import geodesic_reference, learner_config, run

__all__ = [
    "ALGOS",
    "CLAIM",
    "CUSTOM_ID",
    "DECLARED",
    "ECHOES",
    "ECHO_DRAWS",
    "LEARNER_CHECKPOINTS",
    "MAZES",
    "MIN_TIME_LIMIT",
    "QUICK_BUDGET",
    "REFERENCES",
    "STEPS_PER_CELL",
    "UNTRAINED",
    "against_nulls",
    "geodesic_reference",
    "is_null",
    "learner_config",
    "resolve_maze",
    "run",
    "verdicts",
]
