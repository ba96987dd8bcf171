"""The boards of a levels-format suite (geometry-v3): one per quality level, and the verdicts.

Each level gets a :class:`~smembed.benchmarks.suite.leaderboard.metrics.Board` of its own,
built by the competence format's :func:`build` from the runs' reads at that level
(:func:`benchmarks.suite.reading.at_level`: "competent" there means "reached the level"), so
cells, ranking (5 runs that reached the level), IQMs and intervals are computed as before. What
is new is here:

- the pairs are judged at the primary level against the margin of
  :data:`benchmarks.suite.reading.MARGIN` and kept only where they survive
  :data:`benchmarks.suite.reading.RULE` (no reversal at the adjacent levels);
- the same pairs on the re-read with half the snapshots (the ``_half`` reads), to show that
  no verdict depends on the snapshot spacing;
- diagnostics per level: Spearman's rho between where the read's nearest snapshot landed
  (``q_hi - level``) and the geometry read, pooled over the runs that reached the level, and
  the same for a read at the first snapshot at or above the level (``direct_``), which is what
  a checkpoint read gives. With bridges (``reading.bridge_steps``) the read is at a measured
  policy, and its own quality (``q_read - level``, :func:`read_point`) takes ``q_hi``'s place
  for the read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import Suite
from smembed.benchmarks.suite.leaderboard.landing import landing
from smembed.benchmarks.suite.leaderboard.metrics import (
    Board,
    _finite,
    _iqm,
    aggregate,
    build,
    domain,
)
from smembed.benchmarks.suite.reading import (
    adjacent_levels,
    at_level,
    check_spacing,
    fresh_strata,
    iqm_difference,
    margin,
    survives,
)


@dataclass
class LevelBoards:
    """Everything the v3 report shows, computed once (:func:`build_levels`)."""

    suite: Suite
    reads: list[dict[str, Any]]
    levels: list[str]
    """Level names in rising order of value (the suite's default values)."""
    primary: str
    boards: dict[str, Board]
    half: dict[str, Board]
    reps: int
    pairs: list[dict[str, Any]] = field(default_factory=list)
    half_pairs: list[dict[str, Any]] = field(default_factory=list)
    diagnostics: list[dict[str, Any]] = field(default_factory=list)
    landing: list[dict[str, Any]] = field(default_factory=list)
    """:data:`~benchmarks.suite.reading.LANDING_RULE` per level and domain (:mod:`.landing`)."""

    @property
    def board(self) -> Board:
        """The primary level's board."""
        return self.boards[self.primary]

    @property
    def measure(self) -> str:
        """The primary measure."""
        return self.suite.measures[0]

    def margin(self, experiments: list[str], m: str | None = None) -> tuple[float, str]:
        """Return the margin over ``experiments`` (:data:`benchmarks.suite.reading.MARGIN`)."""
        from smembed.benchmarks.suite.stats import band_spread

        m = m or self.measure
        band = self.board.band_width(m, experiments)
        strata = fresh_strata(self.reads, m, experiments)
        fresh = math.nan
        if strata:
            _, lo, hi = band_spread(strata, reps=max(self.reps, 200))
            fresh = hi - lo
        assert self.suite.reading is not None
        return margin(band, fresh, self.suite.reading.floor)


def build_levels(
    reads: list[dict[str, Any]], trials: dict[str, Any], suite: Suite, reps: int
) -> LevelBoards:
    """Build and aggregate a board per level, then judge the pairs (module docstring)."""
    assert suite.reading is not None
    values = suite.reading.levels
    names = [k for k, _ in sorted(values.items(), key=lambda kv: kv[1])]
    ms = suite.measures
    boards: dict[str, Board] = {}
    half: dict[str, Board] = {}
    for name in names:
        for target, key in ((boards, name), (half, f"{name}_half")):
            board = build(at_level(reads, key, ms), trials, suite, reps)
            aggregate(board)
            target[name] = board
    lb = LevelBoards(suite, reads, names, suite.reading.primary, boards, half, reps)
    lb.pairs = judge(lb, boards)
    lb.half_pairs = judge(lb, half)
    if suite.reading.spacing_check:
        check_spacing(lb.pairs, lb.half_pairs)
    lb.diagnostics = diagnostics(lb)
    at = {n: {e: x.levels[n] for e, x in suite.experiments.items()} for n in names}
    lb.landing = landing(reads, at, {n: boards[n].learners for n in names}, suite.measures[0])
    return lb


def _ranked_both(board: Board, a: str, b: str, experiments: list[str] | None = None) -> list[str]:
    pool = board.experiments if experiments is None else experiments
    return [e for e in pool if board.cell(a, e).ranked and board.cell(b, e).ranked]


def judge(lb: LevelBoards, boards: dict[str, Board]) -> list[dict[str, Any]]:
    """Every pair of learners ranked together at the primary level, with :data:`RULE` applied."""
    from smembed.benchmarks.suite.stats import iqm_difference_interval, probability_of_improvement

    m, primary = lb.measure, boards[lb.primary]
    order = sorted(primary.learners, key=lambda a: -_finite(primary.rows[a][m][0]))
    near = adjacent_levels(lb.suite.reading.levels if lb.suite.reading else {}, lb.primary)
    over = overshoots(lb)
    out = []
    for i, a in enumerate(order):
        for b in order[i + 1 :]:
            common = _ranked_both(primary, a, b)
            if not common:
                continue
            x, y = primary.tasks(a, m, common), primary.tasks(b, m, common)
            p, lo, hi = probability_of_improvement(x, y, reps=lb.reps)
            diff, d_lo, d_hi = iqm_difference_interval(x, y, reps=lb.reps)
            mg, by = lb.margin(common)
            first = _verdict((p, lo, hi), (diff, d_lo, d_hi), mg)
            adjacent = {}
            for level in near:
                shared = _ranked_both(boards[level], a, b, common)
                adjacent[level] = (
                    iqm_difference(
                        boards[level].tasks(a, m, shared), boards[level].tasks(b, m, shared)
                    )
                    if shared
                    else math.nan
                )
            verdict, reversed_at = survives(first, adjacent, first == "X knows more")
            out.append(
                {"x": a, "y": b, "p_x_better": p, "low": lo, "high": hi, "iqm_difference": diff,
                 "difference_low": d_lo, "difference_high": d_hi, "margin": mg, "margin_by": by,
                 "primary_verdict": first, "verdict": verdict,
                 "reversed_at": reversed_at, "experiments": len(common),
                 "overshoot_difference": _mean(over, a, common) - _mean(over, b, common),
                 **{f"difference_{k}": v for k, v in adjacent.items()}}
            )  # fmt: skip
    return out


def overshoots(lb: LevelBoards) -> dict[tuple[str, str], list[float]]:
    """Return ``(learner, experiment) ->`` its runs' ``q_hi - level`` at the primary level."""
    out: dict[tuple[str, str], list[float]] = {}
    p = lb.primary
    for s in lb.reads:
        if s[f"reached_{p}"] and math.isfinite(s[f"q_hi_{p}"]):
            level = lb.suite.experiments[s["experiment"]].levels[p]
            out.setdefault((s["algo"], s["experiment"]), []).append(s[f"q_hi_{p}"] - level)
    return out


def _mean(over: dict[tuple[str, str], list[float]], algo: str, experiments: list[str]) -> float:
    values = [v for e in experiments for v in over.get((algo, e), [])]
    return float(np.mean(values)) if values else math.nan


def _verdict(
    poi: tuple[float, float, float], difference: tuple[float, float, float], mg: float
) -> str:
    """Return the verdict of the first part of :data:`RULE`, at the primary level.

    ``poi`` is P(X > Y) with its interval, ``difference`` the IQM difference X - Y with its.
    """
    p, lo, hi = poi
    diff, d_lo, d_hi = difference
    if not math.isfinite(p):
        return "too few runs"
    if abs(diff) < mg:
        return "within the spread"
    if lo > 0.5 and d_lo >= mg:
        return "X knows more"
    if hi < 0.5 and d_hi <= -mg:
        return "Y knows more"
    return "not told apart"


def read_point(s: dict[str, Any], level: str) -> float:
    """Return the quality a run's read at ``level`` is at: its bridged read's, else ``q_hi``.

    An interpolated read is at the level itself; where it is interpolated from is ``q_hi``.
    """
    q = s.get(f"q_read_{level}", math.nan)
    return q if isinstance(q, float) and math.isfinite(q) else s[f"q_hi_{level}"]


def diagnostics(lb: LevelBoards) -> list[dict[str, Any]]:
    """Per level: Spearman of the read against where its nearest snapshot landed (module doc)."""
    from scipy.stats import spearmanr

    m = lb.measure
    values = lb.suite.reading.levels if lb.suite.reading else {}
    out = []
    for name in lb.levels:
        runs = [
            s for s in lb.reads
            if s["algo"] in lb.boards[name].learners and s[f"reached_{name}"]
        ]  # fmt: skip
        level = {s["experiment"]: lb.suite.experiments[s["experiment"]].levels[name] for s in runs}
        over = np.array([read_point(s, name) - level[s["experiment"]] for s in runs], dtype=float)
        landed = np.array([s[f"q_hi_{name}"] - level[s["experiment"]] for s in runs], dtype=float)
        read = np.array([s[f"score_{m}_{name}"] for s in runs], dtype=float)
        direct = np.array([s[f"direct_{m}_{name}"] for s in runs], dtype=float)

        def rho(a: np.ndarray, b: np.ndarray) -> float:
            ok = np.isfinite(a) & np.isfinite(b)
            if ok.sum() < 3 or np.ptp(a[ok]) == 0 or np.ptp(b[ok]) == 0:
                return math.nan
            return float(spearmanr(a[ok], b[ok]).statistic)

        where = np.array([domain(s["experiment"]) for s in runs])
        by_domain = {d: rho(over[where == d], read[where == d]) for d in dict.fromkeys(where)}
        out.append(
            {"level": name, "value": values.get(name, math.nan), "runs": len(runs),
             "rho_read": rho(over, read), "rho_direct": rho(landed, direct),
             "rho_by_domain": by_domain,
             "matched": float(np.mean(over <= 0.01)) if over.size else math.nan,
             "median_overshoot": float(np.median(over)) if over.size else math.nan,
             "iqm_read": _iqm(read), "iqm_direct": _iqm(direct)}
        )  # fmt: skip
    return out
