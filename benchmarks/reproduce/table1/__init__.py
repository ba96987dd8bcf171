"""``table1``: RovingEye-v0, mean score and Procrustes error per method (the paper's Table I).

Per seed, 100 evaluation starts drawn uniformly in the largest region of attraction (the same
for every method; ``--eval-starts gradient-reachable`` keeps only those the gradient policy
finishes from): MDS on sensor (pixel) distances, the gradient policy, epsilon-gradient (best of
10 samples per start), the hand-coded oracle, the ballistic policy learned by stochastic
estimation (fit on as many other starts of the region, then interpolated; and fit on the
evaluation starts, a row that is true by construction and counts in no verdict), and SB3 agents
trained by ``smembed train``'s code: PPO with the 16 moves and PPO with one continuous jump.
``--image`` runs it on another image.
"""

from smembed.benchmarks.reproduce.table1.analysis import CLAIM
from smembed.benchmarks.reproduce.table1.run import SHARED_WORK, TAKES_IMAGE, run

__all__ = ["CLAIM", "SHARED_WORK", "TAKES_IMAGE", "run"]
