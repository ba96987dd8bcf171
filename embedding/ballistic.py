"""The paper's ballistic special case (section IV.B): each start's one jump is its coordinate.

:func:`evaluate_ballistic` rolls the policy out for one step from every start and takes that
action's motor vector as the start's embedding: no distances, no MDS. It returns the same
:class:`~embedding.report.EmbeddingReport` as :func:`embedding.pipeline.evaluate`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed._timing import timed
from smembed.embedding.mds import N_SPECTRUM
from smembed.embedding.procrustes import procrustes
from smembed.embedding.protocol import Policy
from smembed.embedding.quality import _finish, _rollout_head, policy_quality
from smembed.embedding.report import EmbeddingReport, MeasureInput, compute_measures
from smembed.embedding.settings import DEFAULTS, MeasurementSettings

__all__ = ["evaluate_ballistic"]


def evaluate_ballistic(
    policy: Policy,
    env: Any,
    starts: npt.ArrayLike | None = None,
    *,
    n_samples: int = DEFAULTS.n_samples,
    aggregate: str = DEFAULTS.aggregate,
    deterministic: bool = DEFAULTS.deterministic,
    seed: int | None = None,
    n_starts: int | None = None,
    n_spectrum: int = N_SPECTRUM,
) -> EmbeddingReport:
    """Measure the ballistic special case (paper, IV.B): each start's jump is its coordinate.

    ``policy`` is rolled out for **one** step from every start; the embedding of a start is the
    motor vector of that single action (zero for a start on the goal), with no distances and no
    MDS. Its ``eigenvalues`` are those of the centred points' Gram matrix (the squared singular
    values, padded with zeros), so the scree plot compares with MDS embeddings; the
    ``negative_share`` is 0.

    Parameters
    ----------
    policy, env, starts, deterministic, seed, n_starts
        As in :func:`evaluate`.
    n_samples : int, default=1
        Jumps per start (stochastic policies).
    aggregate : {"best", "mean"}, default="best"
        ``"best"``: the highest-scoring jump per start; ``"mean"``: the mean motor vector.
    n_spectrum : int, default=10
        Eigenvalues reported.

    Returns
    -------
    EmbeddingReport
        ``method="ballistic"``; ``success_rate`` tells how many jumps landed on the goal.
    """
    t_start = time.perf_counter()
    # the checks of every measurement (embedding.settings); a jump has no distance or MDS
    MeasurementSettings(n_samples=n_samples, aggregate=aggregate, deterministic=deterministic)
    timings: dict[str, float] = {}
    trajs = _rollout_head(
        policy, env, starts, timings, 1, n_samples=n_samples, deterministic=deterministic,
        max_steps=1, seed=seed, n_starts=n_starts,
    )  # fmt: skip
    used = trajs.best() if aggregate == "best" else trajs
    points = np.array(
        [np.mean([m.sum(axis=0) for m in per_start], axis=0) for per_start in used.motor]
    ).reshape(trajs.n_starts, trajs.d_motor)
    eig = _jump_spectrum(points, n_spectrum)
    same = "all ballistic actions identical: procrustes_error is 1.0 by definition."
    with timed(timings, "procrustes"):
        fit = procrustes(trajs.starts, points)
    report = EmbeddingReport(
        method="ballistic", points=points, aligned_points=fit.aligned, poses=trajs.starts,
        eigenvalues=eig, weights=eig / eig.sum() if eig.sum() > 0 else np.zeros_like(eig),
        negative_share=0.0, procrustes_error=fit.error, timings=timings,
        warnings=[] if eig.sum() > 0 else [same],
    )  # fmt: skip
    _ballistic_measures(report, np.asarray(used.reached.all(axis=1), dtype=bool))
    return _finish(report, policy_quality(used, env), trajs, t_start)


def _jump_spectrum(points: npt.NDArray[np.float64], n_spectrum: int) -> npt.NDArray[np.float64]:
    """Return the ``n_spectrum`` top eigenvalues of the centred points' Gram matrix (padded)."""
    sv = np.linalg.svd(points - points.mean(axis=0), compute_uv=False) ** 2
    m = min(n_spectrum, len(points))
    eig = np.zeros(m)
    eig[: min(m, sv.size)] = sv[:m]
    return eig


def _ballistic_measures(report: EmbeddingReport, reached: npt.NDArray[np.bool_]) -> None:
    """Set coverage, and the error over the reached starts as their own Procrustes fit."""
    report.measures = compute_measures(
        MeasureInput(report, reached, None, "ballistic", 1, "auto", None)
    )
    if reached.sum() >= 3:
        report.measures["error_reached"] = float(
            procrustes(report.poses[reached], report.points[reached]).error
        )
