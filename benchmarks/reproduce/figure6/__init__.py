"""``figure6``: ground truth, gradient and ballistic embeddings of the same points (Figure 6).

Seed 0's evaluation starts (random points of the largest region of attraction, those of
``table1``), each embedding aligned on the truth by Procrustes and every point linked to its true
pose. Both ballistic variants are drawn: fit on other starts of the region (new eyes get
interpolated jumps; the one the verdict uses) and fit on these starts (the paper's, presumably:
its error is 0 by construction, so it is drawn, labelled and left out of the verdict).
``--image`` runs it on another image.
"""

from smembed.benchmarks.reproduce.figure6.analysis import CLAIM
from smembed.benchmarks.reproduce.figure6.run import SHARED_WORK, TAKES_IMAGE, run

__all__ = ["CLAIM", "SHARED_WORK", "TAKES_IMAGE", "run"]
