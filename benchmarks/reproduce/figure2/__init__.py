"""Figure 2: the barrier situation, embodied Isomap in 2-D and 3-D against sensorimotor 2-D.

For every layout of :data:`benchmarks.reproduce._grid.LAYOUTS_COMPARED` and seed: LSPI trained
to its fixed point gives the (optimal) policy; its sensorimotor embedding (the paper's DTW,
2-D classical MDS) and embodied Isomap in 2-D and 3-D (the same starts, 10 000 random
exploration steps) are measured by Procrustes against the true poses. For 3-D Isomap the poses
are zero-padded (:func:`embedding.evaluate_isomap`), so the error is that of the best rotation
of the 3-D points onto the floor plane.

Dimensionality the way Isomap tests it (Tenenbaum, de Silva & Langford 2000): the residual
variance ``1 - R**2`` between each method's input distances (DTW; graph geodesics) and the
distances of its 1- to 6-dimensional MDS points (:func:`embedding.mds.residual_variance`).
Action Respecting Embedding (:func:`embedding.evaluate_are`, an SDP) runs on seed 0 only.

Files: ``figure2.png`` (seed 0: one column per layout, one row per method); ``figure2.csv`` (one
row per layout, seed and method); ``figure2_points.csv`` (the plotted points: each start's
true pose and aligned embedding, seed 0); ``figure2_residual_variance.csv`` (per layout, seed,
method and dimension); ``figure2_are.csv`` (ARE per layout, seed 0).
"""

from smembed.benchmarks.reproduce.figure2.analysis import CLAIM, dimension
from smembed.benchmarks.reproduce.figure2.run import run

__all__ = ["CLAIM", "dimension", "run"]
