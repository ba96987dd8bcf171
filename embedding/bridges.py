"""Policies between two snapshots, to read a run at a level it jumps past (issue 28).

A learner whose quality jumps past a level between two adjacent snapshots (a PPO rollout, a
DQN stretch of 1 % of the budget, an LSPI iteration) has no kept policy at the level: its
bracket (:func:`embedding.reading.bracket`) may span 0.2 of quality, and a read interpolated
between the ends' geometries still depends on how far past the level the upper end landed.
A **bridge** is a policy on the straight segment between the bracket's two ends in parameter
space, ``theta(alpha) = theta_lo + alpha (theta_hi - theta_lo)`` (:func:`blend`; the
observation normalisation is blended the same way): for nearby iterates of one run the
segment is the path the learner's update took, straightened (Goodfellow, Vinyals & Saxe 2015
measure losses along such segments). :func:`bridge_search` finds an ``alpha`` whose policy's
quality lies in ``[level, level + tolerance]`` with scipy's Brent method on the quality alone
(a rollout per step, no embedding), and :func:`narrow` gives the level's bracket on the
segment: the first evaluated policy at or above the level and the one before it. Both are
embedded, and the run is read between them as between a bracket's two snapshots
(:func:`embedding.reading.read_curve`, with the bridges among its points): at the level, from
policies whose qualities lie close around it where the search got there (the upper one's
quality is recorded, ``q_read``).

By construction a bridge is not a policy the learner held: it is the nearest policy to one at
the level that the kept snapshots allow. Where the quality is a step function of ``alpha`` (a
greedy policy whose action changes in a state many starts pass through) the search may not get
within the tolerance in ``steps`` rollouts, and the narrowed bracket stays as wide as that step.

The geometry suite's reading turns bridges on with ``reading.bridge_steps``; no shipped suite
does (``results/bridges/README.md``: on v4's grid and eye trials they matched quality better, but
made each read noisier and cost more than the suite's budget for measuring).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterable, Mapping
from typing import Any

__all__ = [
    "blend",
    "blend_normalization",
    "bridge_search",
    "is_bridge_row",
    "narrow",
    "read_points",
]

#: A bridge: its bracket's two snapshot indices and how far from the first it lies.
Key = tuple[int, int, float]


def is_bridge_row(row: Mapping[str, Any]) -> bool:
    """Whether a written row is a bridge's: its ``bridge_alpha`` is a finite number.

    A snapshot's row leaves the column empty (``""`` in a CSV read back) or has none; the one
    test that the suite's row keys and its reading both use, so they never disagree.
    """
    value = row.get("bridge_alpha")
    try:
        return value not in (None, "") and math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def blend(lo: dict[str, Any], hi: dict[str, Any], alpha: float) -> dict[str, Any]:
    """Return the state dict ``lo + alpha (hi - lo)`` (floating tensors; others are ``hi``'s)."""
    import torch

    return {
        k: torch.lerp(lo[k], v, float(alpha)) if torch.is_floating_point(v) else v.clone()
        for k, v in hi.items()
    }


def blend_normalization(lo: Any, hi: Any, alpha: float) -> Any:
    """Blend two VecNormalize ``(obs_rms, ret_rms)`` pairs: means and variances (None: ``hi``)."""
    if lo is None or hi is None:
        return copy.deepcopy(hi)
    out = copy.deepcopy(hi)
    for o, a, b in zip(out, lo, hi, strict=True):
        if o is not None and a is not None:
            _blend_rms(o, a, b, alpha)
    return out


def _blend_rms(out: Any, a: Any, b: Any, alpha: float) -> None:
    if isinstance(out, dict):  # a Dict observation space: one RunningMeanStd per key
        for k in out:
            _blend_rms(out[k], a[k], b[k], alpha)
        return
    out.mean = a.mean + alpha * (b.mean - a.mean)
    out.var = a.var + alpha * (b.var - a.var)


def bridge_search(
    quality_of: Callable[[float], float],
    q_lo: float,
    q_hi: float,
    level: float,
    tolerance: float,
    steps: int,
) -> dict[float, float]:
    """Evaluate bridge policies until one's quality is in ``[level, level + tolerance]``.

    Parameters
    ----------
    quality_of : callable
        ``alpha`` in (0, 1) -> the quality of the policy :func:`blend` gives there.
    q_lo, q_hi : float
        The bracket's qualities, ``q_lo < level <= q_hi`` (NaN: below every level).
    level, tolerance : float
    steps : int
        At most this many policies are evaluated (scipy's ``brentq`` iterations).

    Returns
    -------
    dict
        ``alpha -> quality`` of the evaluated bridges (empty when ``q_hi`` is already within
        the tolerance, or ``steps`` is 0).
    """
    from scipy.optimize import brentq

    if steps <= 0 or not q_hi - level > tolerance:
        return {}
    target = level + tolerance / 2
    seen: dict[float, float] = {}

    def f(alpha: float) -> float:
        if alpha <= 0.0:
            q = q_lo
        elif alpha >= 1.0:
            q = q_hi
        else:
            if alpha not in seen:
                seen[alpha] = float(quality_of(alpha))
            q = seen[alpha]
        if not math.isfinite(q):
            return -1.0  # a failed evaluation is below every level
        if level <= q <= level + tolerance:
            return 0.0  # brentq stops at an exact root
        return q - target

    # f(0) < 0 < f(1): q_lo is below the level and q_hi above level + tolerance
    brentq(f, 0.0, 1.0, xtol=1e-4, maxiter=steps, full_output=True, disp=False)
    return seen


def narrow(
    level: float, q_lo: float, q_hi: float, found: Iterable[tuple[float, float]]
) -> tuple[float, float]:
    """Return the level's bracket on a segment: ``(alpha_below, alpha_above)``.

    As :func:`embedding.reading.bracket` on the snapshots: ``alpha_above`` is the first
    evaluated point of the segment at or above ``level`` and ``alpha_below`` the evaluated
    point before it. ``found`` are the bridges' ``(alpha, quality)``; the segment's ends are
    ``alpha`` 0 (quality ``q_lo``, below the level) and 1 (``q_hi``, at or above it); a NaN
    quality is below every level. For one :func:`bridge_search` these are the two ends of
    Brent's last bracket (it keeps the level's crossing between them), whatever the quality
    does elsewhere on the segment.
    """
    points = sorted([(0.0, q_lo), *found, (1.0, q_hi)])
    for k, (alpha, q) in enumerate(points):
        if k and math.isfinite(q) and q >= level:
            return points[k - 1][0], alpha
    return points[-2][0], 1.0


def read_points(
    brackets: Mapping[tuple[str, int], Any],
    qualities: Mapping[int, float],
    levels: Mapping[str, float],
    quality_of: Callable[[int, int, float], float],
    steps: int,
    tolerance: float,
) -> tuple[dict[Key, float], dict[tuple[str, int], tuple[Any, Any]]]:
    """Search every bracket's segment; return the bridges and where each level is read.

    ``brackets`` are ``(level name, stride) ->`` :class:`~embedding.brackets.Bracket` on the
    snapshots, ``qualities`` the evaluated snapshots', ``levels`` name -> value, ``quality_of``
    ``(lower, upper, alpha) ->`` a bridge's quality (each asked once); ``steps`` and
    ``tolerance`` are :func:`bridge_search`'s. A segment already holding a bridge within the
    tolerance of a level (another level's search found it) is not searched again for it.

    Returns
    -------
    bridges : dict
        ``(lower, upper, alpha) -> quality`` of every evaluated bridge.
    reads : dict
        ``(level name, stride) -> (below, above)``: the two points the level is read between,
        each a snapshot index or a bridge's key (:func:`narrow` over every search's bridges
        on the segment); the bracket's own ends where no bridge narrows it. Censored levels
        are left out.
    """
    bridges: dict[Key, float] = {}

    def on(lo: int, hi: int) -> list[tuple[float, float]]:
        return [(k[2], q) for k, q in bridges.items() if k[:2] == (lo, hi)]

    for (name, _), b in brackets.items():
        if b.upper is None or b.lower is None or steps <= 0:
            continue
        lo, hi, level = b.lower, b.upper, levels[name]

        def ask(alpha: float, lo: int = lo, hi: int = hi) -> float:
            key = (lo, hi, float(alpha))
            if key not in bridges:
                bridges[key] = float(quality_of(*key))
            return bridges[key]

        if not any(level <= q <= level + tolerance for _, q in on(lo, hi)):
            bridge_search(ask, qualities[lo], qualities[hi], level, tolerance, steps)
    reads: dict[tuple[str, int], tuple[Any, Any]] = {}
    for (name, stride), b in brackets.items():  # narrowed by every search's bridges
        if b.upper is None:
            continue
        if b.lower is None:
            reads[(name, stride)] = (None, b.upper)
            continue
        ends = narrow(levels[name], qualities[b.lower], qualities[b.upper], on(b.lower, b.upper))
        reads[(name, stride)] = tuple(
            b.lower if a == 0.0 else b.upper if a == 1.0 else (b.lower, b.upper, a) for a in ends
        )
    return bridges, reads
