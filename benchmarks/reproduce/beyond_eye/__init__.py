"""``beyond-eye``: SB3 agents over training on RovingEye, and trajectory-distance variants.

1. The agents of ``table1`` (PPO with the 16 moves; PPO with one continuous jump), trained by
   ``smembed train``'s code: Procrustes error and mean score at every checkpoint of the
   embedding callback, and the Spearman rank correlation between them across checkpoints.
2. The paper's DTW against the other trajectory distances of :mod:`embedding.distances`
   (``dtw-remaining``, ``goal-aligned``) on the same multi-step policies and starts.
"""

from smembed.benchmarks.reproduce.beyond_eye.analysis import CLAIM
from smembed.benchmarks.reproduce.beyond_eye.run import SHARED_WORK, TAKES_IMAGE, run

__all__ = ["CLAIM", "SHARED_WORK", "TAKES_IMAGE", "run"]
