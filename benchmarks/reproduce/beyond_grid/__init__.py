"""Beyond the paper on GridWorld-v0: DQN and PPO checkpoints, and the trajectory distances.

1. DQN and PPO (``benchmarks/hyperparams/{dqn,ppo}.yml``, a shorter budget) train on the default
   ``open`` layout (``--layout``: that world instead) through
   :func:`benchmarks.train.prepare`, whose
   :class:`~embedding.callback.SensorimotorEmbeddingCallback` measures the embedding (paper's
   DTW, 2-D) at evenly spaced checkpoints. Per seed, the Spearman rank correlation between
   policy quality (optimality, SPL) and Procrustes error across the checkpoints says whether a
   better policy gave a better map (negative: it did).
2. The trajectory distances of :data:`embedding.distances.DISTANCES` (``dtw``, the paper's;
   ``dtw-remaining``; ``goal-aligned``) on the same policies: LSPI at its fixed point on four
   layouts (``--layout``: that one), the final DQN and PPO policies, and a random walk.

Files: ``beyond-grid.png`` (error and quality against timesteps; error against quality),
``beyond-grid_distances.png``; ``beyond-grid_checkpoints.csv`` (algo, seed, checkpoint),
``beyond-grid_spearman.csv`` (algo, seed), ``beyond-grid_distances.csv`` (policy, layout,
seed, distance).
"""

from smembed.benchmarks.reproduce.beyond_grid.analysis import CLAIM
from smembed.benchmarks.reproduce.beyond_grid.run import run

__all__ = ["CLAIM", "run"]
