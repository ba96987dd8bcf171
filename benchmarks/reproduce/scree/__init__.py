"""``scree``: normalised weight of the first ten components (the paper's Figure 3).

Every method of ``table1`` (the paper's, the extra ballistic one and the SB3 agents) on the same
evaluation starts, mean over seeds; ``--image`` runs it on another image. The ballistic
methods embed 2-D jumps, so their weight beyond two components is 0 for any set of jumps: true
by construction, shown and left out of the verdict.
"""

from smembed.benchmarks.reproduce.scree.analysis import CLAIM
from smembed.benchmarks.reproduce.scree.run import SHARED_WORK, TAKES_IMAGE, run

__all__ = ["CLAIM", "SHARED_WORK", "TAKES_IMAGE", "run"]
