"""Brackets of a run's quality levels on its snapshots, and reads between their ends.

The search half of :mod:`embedding.reading` (its docstring says how a run is read): which
snapshots to evaluate so that each level's bracket joins adjacent snapshots (:func:`search`),
the bracket itself (:func:`bracket`), and the geometry at exactly a level from a bracket's
embedded ends (:func:`interpolate`, :func:`read_curve`). Functions of qualities and numbers
only: no policy, env or model.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from smembed._checks import Int, check

__all__ = ["COARSE", "STRIDES", "Bracket", "bracket", "interpolate", "read_curve", "search"]

#: The coarse grid's step, and the snapshot grids a run is read on (2: every other snapshot).
COARSE, STRIDES = 10, (1, 2)


# -- the search, on qualities alone --------------------------------------------------------------
@dataclass(frozen=True)
class Bracket:
    """Where a run first reaches a quality level, on one snapshot grid.

    ``upper`` is the first evaluated snapshot on the grid whose quality is at or above
    ``level`` (None: the run never reached it, censored); ``lower`` the evaluated grid snapshot
    before it (None when ``upper`` is the grid's first).
    """

    level: float
    stride: int
    lower: int | None
    upper: int | None

    @property
    def censored(self) -> bool:
        """Whether the run never reached the level."""
        return self.upper is None


def _on_grid(index: int, stride: int, last: int) -> bool:
    return index % stride == 0 or index == last


def _reached(q: float, level: float) -> bool:
    return math.isfinite(q) and q >= level


def bracket(
    qualities: Mapping[int, float], level: float, stride: int = 1, last: int | None = None
) -> Bracket:
    """Return the first evaluated snapshot at or above ``level`` and the one before it.

    Parameters
    ----------
    qualities : mapping of snapshot index -> quality
        The evaluated snapshots (NaN: the evaluation failed, below every level).
    level : float
    stride : int, default=1
        Read on every ``stride``-th snapshot (and the last): 2 re-reads with half of them.
    last : int, optional
        The run's last snapshot (default: the highest evaluated index); always on the grid.
    """
    top = max(qualities) if last is None else last
    grid = sorted(i for i in qualities if _on_grid(i, stride, top))
    for k, i in enumerate(grid):
        if _reached(qualities[i], level):
            return Bracket(level, stride, grid[k - 1] if k else None, i)
    return Bracket(level, stride, grid[-1] if grid else None, None)


def search(
    quality_of: Callable[[int], float],
    n: int,
    levels: Sequence[float],
    coarse: int = COARSE,
    strides: Sequence[int] = STRIDES,
) -> dict[int, float]:
    """Evaluate just enough snapshots that every level's bracket joins adjacent snapshots.

    Quality is evaluated on every ``coarse``-th snapshot and the last; then, for each level
    and stride, the bracket of the snapshots evaluated so far (:func:`bracket`) is bisected on
    that stride's grid until no unevaluated grid snapshot lies between its ends. Repeated until
    no bracket changes, so that :func:`bracket` of the returned qualities gives the same
    brackets to whoever reads them again (the suite's report).

    Parameters
    ----------
    quality_of : callable
        Snapshot index -> quality (each index is asked once).
    n : int
        Number of snapshots (indices ``0 .. n - 1``).
    levels : sequence of float
    coarse : int, default=10
    strides : sequence of int, default=(1, 2)

    Returns
    -------
    dict
        Evaluated snapshot index -> quality.
    """
    check("n", n, Int(low=1))
    check("coarse", coarse, Int(low=1))
    last = n - 1
    q: dict[int, float] = {}

    def ask(i: int) -> float:
        if i not in q:
            q[i] = float(quality_of(i))
        return q[i]

    for i in sorted({*range(0, n, coarse), last}):
        ask(i)
    changed = True
    while changed:
        changed = False
        for level in sorted(levels):
            for stride in sorted(strides, reverse=True):
                b = bracket(q, level, stride, last)
                if b.upper is None:
                    continue
                low = -1 if b.lower is None else b.lower
                gap = [i for i in range(low + 1, b.upper) if _on_grid(i, stride, last)]
                if not gap:
                    continue
                lo, hi = -1, len(gap)  # gap[lo] < level (or the lower end), gap[hi] >= level
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    if _reached(ask(gap[mid]), level):
                        hi = mid
                    else:
                        lo = mid
                changed = True
    return q


def interpolate(level: float, q_lo: float, g_lo: float, q_hi: float, g_hi: float) -> float:
    """Geometry at exactly ``level``, linear in quality between a bracket's two ends.

    ``q_hi >= level > q_lo``; where ``q_hi == level`` (or the ends share a quality) it is
    ``g_hi``. NaN when a needed end is NaN.
    """
    if q_hi == level or not q_hi > q_lo:
        return g_hi
    t = (level - q_lo) / (q_hi - q_lo)
    return g_lo + t * (g_hi - g_lo)


def read_curve(
    level: float,
    qualities: Sequence[float],
    geometries: Sequence[float],
    ends: tuple[float, float, float, float],
) -> float:
    """Geometry at exactly ``level`` from a run's embedded snapshots, by a monotone cubic.

    The run's embedded snapshots give points (quality, geometry); scipy's
    ``PchipInterpolator`` through them (sorted by quality, points at one quality averaged) is
    evaluated at ``level``. Between a bracket's two ends it follows the curve's bend (the slopes
    at the ends come from the neighbouring points), where a straight line between the ends
    (:func:`interpolate`) overestimates a convex curve and underestimates a concave one by an
    amount that grows with the bracket: a learner that jumps past a level in large updates
    would be read higher than one that creeps up to it. With fewer than three distinct
    qualities, or a level outside the bracket, it is :func:`interpolate` of ``ends``
    (``q_lo, g_lo, q_hi, g_hi``).
    """
    from scipy.interpolate import PchipInterpolator

    q_lo, g_lo, q_hi, g_hi = ends
    line = interpolate(level, q_lo, g_lo, q_hi, g_hi)
    q = np.asarray(qualities, dtype=float)
    g = np.asarray(geometries, dtype=float)
    ok = np.isfinite(q) & np.isfinite(g)
    xs, inverse = np.unique(q[ok], return_inverse=True)
    if xs.size < 3 or not (q_lo < level <= q_hi) or not math.isfinite(line):
        return line
    ys = np.bincount(inverse, weights=g[ok]) / np.bincount(inverse)
    return float(PchipInterpolator(xs, ys)(level))
