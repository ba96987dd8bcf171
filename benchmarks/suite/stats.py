"""rliable's estimators (Agarwal et al., "Deep RL at the Edge of the Statistical Precipice", 2021).

Implemented on scipy rather than by importing the ``rliable`` package: rliable 1.2.0 (the
current release) imports ``arch``, and ``arch`` 7.2 fails at import with the pandas 3 that
``ray[tune]`` installs (``deprecate_kwarg() missing 1 required positional argument``), besides
pulling in statsmodels and seaborn. The estimators are rliable's, on scipy's primitives:

- the interquartile mean is ``scipy.stats.trim_mean(x, 0.25)`` over all runs of all tasks
  (rliable's ``aggregate_iqm`` is exactly that call);
- stratified bootstrap confidence intervals: ``scipy.stats.bootstrap`` with one sample per task
  and ``paired=False`` resamples the runs of each task independently, which is rliable's
  ``StratifiedBootstrap``; percentile intervals, rliable's default;
- probability of improvement ``P(X > Y)``: per task the Mann-Whitney statistic
  ``P(x > y) + P(x = y) / 2`` over all pairs of runs, averaged over tasks, with a stratified
  bootstrap interval over both algorithms' runs;
- performance profiles: per threshold ``tau`` the share of runs scoring above ``tau``,
  averaged over tasks (each task weighs the same), with stratified bootstrap bands.

Here a task is an experiment and a run is a seed. A task with a single run is held fixed in the
resamples (there is nothing to resample).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt
from scipy import stats

Tasks = Sequence[npt.ArrayLike]
"""Scores of one algorithm: one 1-d array of runs per task (tasks may differ in run count)."""


def iqm(scores: npt.ArrayLike) -> float:
    """Interquartile mean: the mean of the middle 50 % of the scores (25 % cut at each end)."""
    x = np.asarray(scores, dtype=float).ravel()
    return float(stats.trim_mean(x, 0.25)) if x.size else float("nan")


def _clean(tasks: Tasks) -> list[npt.NDArray[np.float64]]:
    out = [np.asarray(t, dtype=float).ravel() for t in tasks]
    out = [t[np.isfinite(t)] for t in out]
    return [t for t in out if t.size]


def _bootstrap(
    groups: list[list[npt.NDArray[np.float64]]],
    statistic: Callable[..., npt.NDArray[np.float64]],
    reps: int,
    seed: int,
    confidence: float,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Stratified bootstrap of ``statistic(*groups)``, each group a list of per-task samples.

    ``statistic`` gets, per group, a list of arrays of shape (..., n_runs) and returns an array
    of shape (k, ...). Returns the point estimate and the interval ends, each of shape (k,).
    """
    flat = [t for g in groups for t in g]
    sizes = [len(g) for g in groups]
    point = np.asarray(statistic(*groups), dtype=float).reshape(-1)
    free = [i for i, t in enumerate(flat) if t.size >= 2]
    if not free or reps < 1:
        return point, point.copy(), point.copy()

    def resampled(*samples: npt.NDArray[np.float64], axis: int = -1) -> npt.NDArray[np.float64]:
        batch = samples[0].shape[:-1]
        full: list[npt.NDArray[np.float64]] = []
        it = iter(samples)
        for i, t in enumerate(flat):
            full.append(next(it) if i in free else np.broadcast_to(t, (*batch, t.size)))
        out, k = [], 0
        for n in sizes:
            out.append(full[k : k + n])
            k += n
        return np.asarray(statistic(*out), dtype=float).reshape(len(point), *batch)

    res = stats.bootstrap(
        tuple(flat[i] for i in free),
        resampled,
        paired=False,
        vectorized=True,
        n_resamples=reps,
        confidence_level=confidence,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    lo = np.asarray(res.confidence_interval.low, dtype=float).reshape(-1)
    hi = np.asarray(res.confidence_interval.high, dtype=float).reshape(-1)
    # identical resamples give no interval (nan): it is the point itself
    return point, np.where(np.isfinite(lo), lo, point), np.where(np.isfinite(hi), hi, point)


def iqm_interval(
    tasks: Tasks, reps: int = 2000, seed: int = 0, confidence: float = 0.95
) -> tuple[float, float, float]:
    """IQM over all runs of all tasks, with its stratified bootstrap interval.

    Returns
    -------
    point, low, high : float
        NaN when there is no finite score.
    """
    t = _clean(tasks)
    if not t:
        return (float("nan"),) * 3

    def stat(ts: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
        x = np.concatenate(ts, axis=-1)
        return np.asarray([stats.trim_mean(x, 0.25, axis=-1)])

    p, lo, hi = _bootstrap([t], stat, reps, seed, confidence)
    return float(p[0]), float(lo[0]), float(hi[0])


def _poi(xs: list[npt.NDArray[np.float64]], ys: list[npt.NDArray[np.float64]]) -> float:
    per_task = []
    for x, y in zip(xs, ys, strict=True):
        gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
        eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
        per_task.append(gt + 0.5 * eq)
    return np.mean(per_task, axis=0)


def _shared_tasks(
    x: Tasks, y: Tasks
) -> tuple[list[npt.NDArray[np.float64]], list[npt.NDArray[np.float64]]]:
    """Return X's and Y's finite runs on the tasks where both have one (same order)."""
    pairs = [
        (a, b)
        for a, b in zip(
            [np.asarray(v, float)[np.isfinite(v)] for v in x],
            [np.asarray(v, float)[np.isfinite(v)] for v in y],
            strict=True,
        )
        if a.size and b.size
    ]
    return [a for a, _ in pairs], [b for _, b in pairs]


def probability_of_improvement(
    x: Tasks, y: Tasks, reps: int = 2000, seed: int = 0, confidence: float = 0.95
) -> tuple[float, float, float]:
    """``P(X > Y)`` over the tasks both have, with its stratified bootstrap interval.

    Parameters
    ----------
    x, y : one array of runs per task, the same tasks in the same order (a task where either
        has no finite score is left out)
    """
    xs, ys = _shared_tasks(x, y)
    if not xs:
        return (float("nan"),) * 3

    def stat(
        a: list[npt.NDArray[np.float64]], b: list[npt.NDArray[np.float64]]
    ) -> npt.NDArray[np.float64]:
        return np.asarray([_poi(a, b)])

    p, lo, hi = _bootstrap([xs, ys], stat, reps, seed, confidence)
    return float(p[0]), float(lo[0]), float(hi[0])


def iqm_difference_interval(
    x: Tasks, y: Tasks, reps: int = 2000, seed: int = 0, confidence: float = 0.95
) -> tuple[float, float, float]:
    """IQM of X's runs minus Y's over the tasks both have, with its stratified bootstrap interval.

    Each task's runs of X and of Y are resampled independently (rliable's stratified bootstrap
    of each algorithm), and the IQMs are over all runs of all tasks, as :func:`iqm_interval`.

    Parameters
    ----------
    x, y : one array of runs per task, the same tasks in the same order (a task where either
        has no finite score is left out)
    """
    xs, ys = _shared_tasks(x, y)
    if not xs:
        return (float("nan"),) * 3

    def stat(
        a: list[npt.NDArray[np.float64]], b: list[npt.NDArray[np.float64]]
    ) -> npt.NDArray[np.float64]:
        ia = stats.trim_mean(np.concatenate(a, axis=-1), 0.25, axis=-1)
        ib = stats.trim_mean(np.concatenate(b, axis=-1), 0.25, axis=-1)
        return np.asarray([ia - ib])

    p, lo, hi = _bootstrap([xs, ys], stat, reps, seed, confidence)
    return float(p[0]), float(lo[0]), float(hi[0])


def performance_profile(
    tasks: Tasks,
    taus: npt.ArrayLike,
    reps: int = 2000,
    seed: int = 0,
    confidence: float = 0.95,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Share of runs scoring above each ``tau`` (averaged over tasks), with bootstrap bands.

    Returns
    -------
    profile, low, high : ndarray of shape (len(taus),)
    """
    tau = np.asarray(taus, dtype=float).ravel()
    t = _clean(tasks)
    if not t:
        nan = np.full(tau.shape, np.nan)
        return nan, nan.copy(), nan.copy()

    def stat(ts: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
        shares = [
            (x[..., None, :] > tau.reshape((1,) * (x.ndim - 1) + (-1, 1))).mean(axis=-1) for x in ts
        ]
        return np.moveaxis(np.mean(shares, axis=0), -1, 0)

    return _bootstrap([t], stat, reps, seed, confidence)


def band_spread(
    strata: Sequence[npt.ArrayLike],
    reps: int = 2000,
    seed: int = 0,
    percentiles: tuple[float, float] = (5.0, 95.0),
) -> tuple[float, float, float]:
    """Spread of the IQM a learner made of reference draws would get: median, low, high.

    Each resample picks one draw at random per stratum (an experiment and seed: the draws are
    the optimal policies with random tie-breaks measured there) and takes the IQM over the
    strata, as a learner's IQM is taken over its runs; the percentiles of those IQMs are the
    band. With one stratum it is the percentiles of the draws themselves.

    Parameters
    ----------
    strata : one 1-d array of draws per stratum (non-finite draws are dropped; empty strata too)
    """
    t = _clean(strata)
    if not t:
        return (float("nan"),) * 3
    rng = np.random.default_rng(seed)
    picked = np.stack([x[rng.integers(x.size, size=reps)] for x in t], axis=1)
    values = stats.trim_mean(picked, 0.25, axis=1) if len(t) > 1 else picked[:, 0]
    lo, hi = np.percentile(values, percentiles)
    return float(np.median(values)), float(lo), float(hi)
