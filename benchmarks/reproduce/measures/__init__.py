"""A graded measure chosen by a criterion declared before the results: every candidate distance.

The paper's error mostly says "did every start arrive" (issue 10). This experiment looks for a
trajectory distance (and a treatment of the trajectories that did not arrive) whose error falls
steadily as the policy improves, and scores every candidate on the same trajectories:

1. **Checkpoints, collected once.** LSPI, DQN, PPO and A2C (``benchmarks/hyperparams/``) train
   on every layout and seed; at evenly spaced checkpoints (LSPI: every policy iteration) the
   greedy policy is rolled out from every start and its actions, whether each start reached the
   goal and its optimality (SPL) are kept. They are cached in ``cache/`` beside the results
   (keyed by the configuration), so a second run scores without training.
2. **Every candidate** of :data:`embedding.distances.DISTANCES` (the paper's ``dtw`` and every
   other, each also as ``-cut``) turns each checkpoint's action sequences (motor vectors) and
   reached flags into a distance matrix; 2-D classical MDS and Procrustes against the true
   starts give its error. No candidate sees poses or policy quality.
3. **The criterion** (:data:`CRITERION`, written into the summary before any number) decides.

Files: ``measures.csv`` (one row per candidate: the criterion's numbers and whether it held),
``measures_checkpoints.csv`` (layout, algo, seed, checkpoint, optimality, coverage and every
candidate's error and aliased share), ``measures.png`` (error against optimality for the paper's
DTW and the graded distance).
"""

from smembed.benchmarks.reproduce.measures.analysis import ALGOS, CLAIM, judge
from smembed.benchmarks.reproduce.measures.run import collect, run, score

__all__ = ["ALGOS", "CLAIM", "collect", "judge", "run", "score"]
