"""Figure 1: LSPI on GridWorld-v0, Procrustes error against policy iteration.

Per seed, ``smembed train``'s machinery (:func:`benchmarks.train.prepare`) trains LSPI on the
default 10 x 10 ``open`` layout with a :class:`~embedding.callback.SensorimotorEmbeddingCallback`
that measures the sensorimotor embedding (the paper's DTW, 2-D classical MDS, Procrustes) of the
greedy policy before the first and after every policy iteration. On the same starts, embodied
Isomap (2-D) and a random-walk policy give the reference lines.

Files: ``figure1.png``; ``figure1.csv`` (seed, iteration and what was measured there; after LSPI
reached its fixed point, rows carry its last value forward with ``measured`` False);
``figure1_mean.csv`` (mean and sd over seeds per iteration, as plotted); ``figure1_references.csv``
(Isomap and random walk per seed).
"""

from smembed.benchmarks.reproduce.figure1.analysis import CLAIM
from smembed.benchmarks.reproduce.figure1.run import run

__all__ = ["CLAIM", "run"]
