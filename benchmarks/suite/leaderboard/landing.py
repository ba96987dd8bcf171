"""Whether a run's read depends on where its snapshot landed: the within-run test.

Issue 28's diagnostic, Spearman's rho between where a read's nearest snapshot landed
(``q_hi - level``) and the read, pooled over runs, mixes two things: the reading's own
dependence on the landing point (a read interpolated along a convex curve from a far bracket
end reads high), and how runs differ (a run that jumps further past a level may know more or
less there, whatever the reading). :data:`benchmarks.suite.reading.LANDING_RULE` separates
them with what every levels-format suite already records: the same run read on every snapshot
and on every other one lands its bracket's upper end at two qualities, while its learner, seed
and training are one. :func:`landing` applies the rule per level and domain; the slopes are
scipy's Theil-Sen estimator (:func:`scipy.stats.theilslopes`), robust to the few reads whose
bracket changes a lot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from smembed.benchmarks.suite.leaderboard.metrics import domain

#: Runs a level and domain needs for a within-run verdict (:data:`reading.LANDING_RULE`).
MIN_LANDING_RUNS = 20
#: |within-run rho| at or under which the read may be free of its landing point.
RHO_BOUND = 0.15
FREE, DEPENDS, UNDECIDED, TOO_FEW = (
    "free of its landing point",
    "depends on its landing point",
    "undecided",
    "too few runs",
)
ALL = "all"


def _slope(y: np.ndarray, x: np.ndarray) -> tuple[float, float, float]:
    """Return the Theil-Sen slope of ``y`` on ``x`` with its 95 % interval (nan: too few)."""
    from scipy.stats import theilslopes

    if len(x) < 3 or np.ptp(x) == 0:
        return math.nan, math.nan, math.nan
    fit = theilslopes(y, x, alpha=0.95)
    return float(fit.slope), float(fit.low_slope), float(fit.high_slope)


def _rho(a: np.ndarray, b: np.ndarray) -> float:
    """:func:`~smembed.benchmarks.common.tables.spearman` of finite arrays, NaN if undefined."""
    from smembed.benchmarks.common.tables import spearman

    rho, _ = spearman(a.tolist(), b.tolist())
    return math.nan if rho is None else rho


def _between(
    runs: Sequence[dict[str, Any]], level: str, value: Mapping[str, float], m: str
) -> np.ndarray:
    """Return (q_hi - level, read) with each (learner, experiment) cell's medians subtracted."""
    cells: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for s in runs:
        pt = (s[f"q_hi_{level}"] - value[s["experiment"]], s[f"score_{m}_{level}"])
        if all(math.isfinite(v) for v in pt):
            cells.setdefault((s["algo"], s["experiment"]), []).append(pt)
    parts = [np.array(p) - np.median(p, axis=0) for p in cells.values() if len(p) >= 3]
    return np.concatenate(parts) if parts else np.empty((0, 2))


def _within(runs: Sequence[dict[str, Any]], level: str, m: str) -> np.ndarray:
    """Return (q_hi_half - q_hi, read_half - read) of the runs whose two upper ends differ."""
    pts = []
    for s in runs:
        if not s.get(f"reached_{level}_half"):
            continue
        pt = (s[f"q_hi_{level}_half"] - s[f"q_hi_{level}"],
              s[f"score_{m}_{level}_half"] - s[f"score_{m}_{level}"])  # fmt: skip
        if all(math.isfinite(v) for v in pt) and pt[0] != 0:
            pts.append(pt)
    return np.array(pts, dtype=float).reshape(-1, 2)


def verdict(n: int, rho: float, within: tuple[float, float, float], between: float) -> str:
    """Return :data:`reading.LANDING_RULE`'s verdict from its figures."""
    _, lo, hi = within
    if n < MIN_LANDING_RUNS or not (math.isfinite(lo) and math.isfinite(between)):
        return TOO_FEW
    if abs(rho) <= RHO_BOUND and not lo <= between <= hi:
        return FREE
    if (between > 0 and lo > 0) or (between < 0 and hi < 0):
        return DEPENDS
    return UNDECIDED


def landing(
    reads: Sequence[dict[str, Any]],
    levels: Mapping[str, Mapping[str, float]],
    learners: Mapping[str, Sequence[str]],
    measure: str,
) -> list[dict[str, Any]]:
    """Return :data:`reading.LANDING_RULE`'s figures per level and domain (and all domains).

    ``reads``: the runs' reads (:func:`benchmarks.suite.reading.run_reads`); ``levels``: per
    level name, each experiment's value; ``learners``: per level, the learners ranked there.
    """
    out = []
    for name, value in levels.items():
        runs = [s for s in reads if s["algo"] in learners[name] and s[f"reached_{name}"]]
        scopes = [ALL, *dict.fromkeys(domain(s["experiment"]) for s in runs)]
        for scope in scopes:
            mine = [s for s in runs if scope == ALL or domain(s["experiment"]) == scope]
            between, within = _between(mine, name, value, measure), _within(mine, name, measure)
            b = _slope(between[:, 1], between[:, 0])[0]
            w = _slope(within[:, 1], within[:, 0])
            rho = _rho(within[:, 0], within[:, 1])
            out.append(
                {"level": name, "scope": scope, "runs": len(within), "rho_within": rho,
                 "slope_within": w[0], "slope_low": w[1], "slope_high": w[2],
                 "slope_between": b, "rho_between": _rho(between[:, 0], between[:, 1]),
                 "verdict": verdict(len(within), rho, w, b)}
            )  # fmt: skip
    return out


def slope_interval(
    rows: Sequence[dict[str, Any]], level: str, scope: str
) -> tuple[float, float] | None:
    """Return the within-run slope's interval a scope's check uses (:data:`LANDING_CHECK`).

    The scope's own at ``level`` where it has :data:`MIN_LANDING_RUNS` runs, else every
    domain's; None where neither has.
    """
    by = {(r["level"], r["scope"]): r for r in rows}
    for key in ((level, scope), (level, ALL)):
        r = by.get(key)
        if r is not None and r["runs"] >= MIN_LANDING_RUNS and math.isfinite(r["slope_low"]):
            return r["slope_low"], r["slope_high"]
    return None


def _num(v: float, digits: int = 2) -> str:
    return f"{v:+.{digits}f}" if math.isfinite(v) else "-"


def landing_table(rows: Sequence[dict[str, Any]]) -> str:
    """Return :func:`landing`'s figures as a markdown table (levels with no such run left out)."""
    from smembed.benchmarks.common.tables import markdown_table

    body = [
        [r["level"], r["scope"], r["runs"], _num(r["rho_within"]),
         f"{_num(r['slope_within'])} [{_num(r['slope_low'])}, {_num(r['slope_high'])}]",
         _num(r["slope_between"]), _num(r["rho_between"]), r["verdict"]]
        for r in rows if r["runs"]
    ]  # fmt: skip
    header = ["level", "scope", "runs whose two upper ends differ", "within-run rho",
              "within-run slope [95 %]", "between-run slope", "between-run rho (within cells)",
              "verdict"]  # fmt: skip
    return markdown_table(header, body) if body else "No run's two upper ends differ."


def landing_note() -> str:
    """Return the text that explains :func:`landing_table` (with the rule, verbatim)."""
    from smembed.benchmarks.suite.reading import LANDING_RULE

    return (
        "**Does a read depend on where its snapshot landed, within runs?** The pooled rho above "
        "mixes the reading's own dependence on the landing point with how runs differ. The "
        "same run read on every other snapshot lands its upper end elsewhere (`q_hi_<level>_half`) "
        "while its learner, seed and training are one. *Within-run rho* and *slope*: of the "
        "read's change (half - all) on the upper end's change, over the runs where it changed "
        "(Theil-Sen, scipy); *between-run slope* and *rho*: of the read on q_hi - level, each "
        "(learner, experiment) cell's medians subtracted. *Verdict*: " + LANDING_RULE
    )


__all__ = [
    "DEPENDS",
    "FREE",
    "MIN_LANDING_RUNS",
    "RHO_BOUND",
    "TOO_FEW",
    "UNDECIDED",
    "landing",
    "landing_note",
    "landing_table",
    "slope_interval",
]
