"""The levels report's ``diagnostics.md``: how well the reads are matched, the re-read, the cost.

Split from :mod:`~smembed.benchmarks.suite.leaderboard.levels_tables`: per level, Spearman's
rho between where a read's snapshot landed and the read (pooled, per domain, within cells);
the within-run test of :data:`~smembed.benchmarks.suite.reading.LANDING_RULE`
(:mod:`~smembed.benchmarks.suite.leaderboard.landing`); the re-read with half the snapshots and
what the spacing and landing checks withheld; the measurement's share of the trials' time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from smembed.benchmarks.suite.leaderboard.landing import (
    landing_note,
    landing_table,
    slope_interval,
)
from smembed.benchmarks.suite.leaderboard.levels import LevelBoards, read_point
from smembed.benchmarks.suite.leaderboard.levels_tables import level_values
from smembed.benchmarks.suite.leaderboard.metrics import (
    domain,
)
from smembed.benchmarks.suite.leaderboard.verdicts import (
    ALL,
    KNOWS,
    Scope,
)
from smembed.benchmarks.suite.reading import (
    LANDING,
    LANDING_CHECK,
    SPACING_RULE,
    check_landing,
    is_embedded,
)
from smembed.benchmarks.suite.scores import _float


def _within(lb: LevelBoards, level: str) -> tuple[float, int]:
    """Return the mean Spearman of (read point - level, read) in (learner, experiment) cells.

    And the number of cells (the read point: :func:`~.levels.read_point`).
    """
    from scipy.stats import spearmanr

    m = lb.measure
    cells: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for s in lb.reads:
        if s["algo"] in lb.board.learners and s[f"reached_{level}"]:
            value = lb.suite.experiments[s["experiment"]].levels[level]
            cells.setdefault((s["algo"], s["experiment"]), []).append(
                (read_point(s, level) - value, s[f"score_{m}_{level}"])
            )
    rhos = []
    for pts in cells.values():
        a = np.array(pts, dtype=float)
        a = a[np.isfinite(a).all(axis=1)]
        if len(a) >= 3 and np.ptp(a[:, 0]) > 0 and np.ptp(a[:, 1]) > 0:
            rhos.append(float(spearmanr(a[:, 0], a[:, 1]).statistic))
    return (float(np.mean(rhos)) if rhos else math.nan), len(rhos)


def _f(v: float, digits: int = 2) -> str:
    return f"{v:+.{digits}f}" if math.isfinite(v) else "-"


def _point(lb: LevelBoards) -> str:
    """Return the name of a read's quality: ``q_read`` with bridges, else ``q_hi``."""
    return "q_read" if lb.suite.bridged else "q_hi"


def reading_table(lb: LevelBoards) -> str:
    """Per level: how well the reads are matched in quality, and whether that moves them."""
    from smembed.benchmarks.common.tables import markdown_table

    body = []
    for d in lb.diagnostics:
        within, n = _within(lb, d["level"])
        body.append(
            [d["level"], level_values(lb.suite, d["level"], lb.board.experiments), d["runs"],
             _f(d["rho_read"]),
             ", ".join(f"{k} {_f(v)}" for k, v in d["rho_by_domain"].items()),
             f"{_f(within)} ({n} cells)", _f(d["rho_direct"]),
             f"{d['matched']:.2f}" if math.isfinite(d["matched"]) else "-",
             f"{d['median_overshoot']:.3f}" if math.isfinite(d["median_overshoot"]) else "-",
             f"{d['iqm_read']:.3f}", f"{d['iqm_direct']:.3f}"]
        )  # fmt: skip
    point = _point(lb)
    header = ["level", "value", "runs reached", f"Spearman ({point} - level, read) pooled",
              "pooled per domain", "mean within cells", "Spearman (q_hi - level, direct read)",
              "share within 0.01", "median overshoot", "IQM read", "IQM direct"]  # fmt: skip
    return markdown_table(header, body)


def reread_table(
    scopes: Sequence[Scope], rows: Sequence[dict[str, Any]], spacing: bool = False
) -> str:
    """Per scope: verdicts on all snapshots, on every other one, and how many changed.

    ``spacing``: the suite has the spacing check (else its column says ``-``).
    """
    from smembed.benchmarks.common.tables import markdown_table

    body = []
    for s in scopes:
        mine = [r for r in rows if r["scope"] == s.name]
        knows = sum(1 for r in mine if r["verdict_all"] in KNOWS)
        half = sum(1 for r in mine if r["verdict_half"] in KNOWS)
        body.append([s.name, len(mine), knows, half, sum(r["changed"] for r in mine),
                     sum(r["reversed"] for r in mine), sum(r["turned"] for r in mine),
                     sum(r["withheld"] for r in mine) if spacing else "-"])  # fmt: skip
    table = markdown_table(["scope", "pairs", "knows more (all snapshots)",
                            "knows more (every other)", "verdicts changed",
                            "knows more appeared, vanished or turned",
                            "knows more turned (target 0)",
                            "withheld by the spacing check"], body)  # fmt: skip
    flips = [f"{r['scope']}: {r['x']}-{r['y']} ({r['verdict_all']} -> {r['verdict_half']})"
             for r in rows if r["reversed"]]  # fmt: skip
    return table + ("\n\nAppeared, vanished or turned: " + "; ".join(flips) + "." if flips else "")


def _has_spacing(lb: LevelBoards) -> bool:
    return lb.suite.reading is not None and lb.suite.reading.spacing_check


def _spacing_note(lb: LevelBoards, rows: Sequence[dict[str, Any]]) -> str:
    """Say what the spacing check did, or that the suite has none (:data:`SPACING_RULE`)."""
    if not _has_spacing(lb):
        return (
            "This suite has no spacing check (`reading.spacing_check`, geometry-v4 and later): "
            "its printed verdicts are those on all snapshots, whatever the re-read says."
        )
    withheld = sum(1 for r in rows if r["scope"] == ALL and r["withheld"])
    return (
        f"*Spacing check:* {SPACING_RULE} Over every experiment it withheld {withheld} "
        "verdict(s); that no printed verdict changes on the re-read is true by construction "
        "and is not evidence."
    )


def _landing_note(lb: LevelBoards, scopes: Sequence[Scope]) -> str:
    """Say what the landing check withheld, or what it would withhold (:data:`LANDING_CHECK`)."""
    import copy

    on = lb.suite.reading is not None and lb.suite.reading.landing_check
    held, unchecked, knows = [], 0, 0
    for s in scopes:
        pairs = s.pairs if on else copy.deepcopy(s.pairs)
        if not on:
            check_landing(pairs, slope_interval(lb.landing, lb.primary, s.name))
        knows += sum(1 for p in pairs if p["verdict_before_landing"] in KNOWS)
        unchecked += sum(1 for p in pairs if p["landing"] == "unchecked")
        held += [
            f"{s.name}: {p['x']}-{p['y']} (difference lower bound "
            f"{p['difference_low']:+.3f}, the reading could add up to "
            f"{p['landing_added_high']:+.3f}, margin {p['margin']:.3f})"
            for p in pairs
            if p["verdict"] == LANDING and p["difference_low"] > 0
        ]
        held += [
            f"{s.name}: {p['x']}-{p['y']} (difference upper bound "
            f"{p['difference_high']:+.3f}, the reading could add down to "
            f"{p['landing_added_low']:+.3f}, margin {p['margin']:.3f})"
            for p in pairs
            if p["verdict"] == LANDING and p["difference_low"] <= 0
        ]
    what = "it withheld" if on else "applied to its pairs it would withhold"
    text = (
        f"*Landing check:* {LANDING_CHECK} " if on else "This suite has no landing check "
        "(`reading.landing_check`, geometry-v5 and later); its printed verdicts are the rule's "
        "and the spacing check's. "
    )  # fmt: skip
    return (
        text
        + f"Over every scope {what} {len(held)} of {knows} verdict(s) of knowing more"
        + (f" ({'; '.join(held)})" if held else "")
        + f"; {unchecked} could not be checked (too few runs whose upper ends differ)."
    )


def cost_table(trials: Mapping[str, dict[str, Any]], results: Sequence[dict[str, Any]]) -> str:
    """Return the measurement's cost per domain: its share of the trials' time (``trials.csv``)."""
    from smembed.benchmarks.common.tables import markdown_table

    per: dict[str, list[float]] = {}
    for t in trials.values():
        if t.get("status") == "done":
            acc = per.setdefault(domain(t["experiment"]), [0, 0.0, 0.0, 0.0, 0.0])
            acc[0] += 1
            acc[1] += _float(t.get("wall_time")) or 0.0
            acc[2] += _float(t.get("eval_time")) or 0.0
    for r in results:
        mine = per.get(domain(r["experiment"]))
        if mine is not None and trials.get(r["trial"], {}).get("status") == "done":
            mine[4 if is_embedded(r) else 3] += _float(r.get("eval_time")) or 0.0
    total = [sum(v[i] for v in per.values()) for i in range(5)]

    def line(name: str, v: list[float]) -> list[Any]:
        share = f"{v[2] / v[1]:.1%}" if v[1] > 0 else "-"
        return [name, int(v[0]), f"{v[1]:,.0f}", f"{v[2]:,.0f}", share, f"{v[3]:,.0f}",
                f"{v[4]:,.0f}"]  # fmt: skip

    body = [line(d, v) for d, v in per.items()] + [line("all", total)]
    return markdown_table(["domain", "trials", "trial time (s)", "measurement (s)",
                           "measurement share", "quality-only evaluations (s)",
                           "embeddings (s)"], body)  # fmt: skip


def diagnostics_md(
    lb: LevelBoards,
    scopes: Sequence[Scope],
    reread_rows: Sequence[dict[str, Any]],
    trials: Mapping[str, dict[str, Any]],
    results: Sequence[dict[str, Any]],
) -> str:
    """Return ``diagnostics.md``: the reading's match, the re-read and the cost, explained."""
    m = lb.measure
    point = (
        "*q_read - level*: how far above the level the policy the run is read at lies (the "
        "bridge or snapshot whose measured geometry is the read, `reading.bridge_steps`; "
        "`q_read_<level>` in `scores.csv`), where *q_hi - level* is how far the first snapshot "
        "at or above it landed (the overshoot a checkpoint read would have). "
        "*Spearman (q_read - level, read) pooled*: "
        if lb.suite.bridged
        else "*q_hi - level*: how far above the level the first snapshot at or above it landed "
        "(the overshoot a checkpoint read would have). *Spearman (q_hi - level, read) pooled*: "
    )
    return "\n".join([
        f"### Diagnostics of the reading ({lb.suite.tag})", "",
        "**Are the reads at matched quality?** Per level, over the learners' runs that reached "
        "it. " + point +
        f"Spearman's rho between that overshoot and the geometry read at the level ({m}), all "
        "runs together (issue 28's target was |rho| <= 0.15: where a snapshot landed should not "
        "move the read; but it also counts how runs differ, which the within-run test below "
        "leaves out); "
        "*per domain*: the same within each domain (the shipped suites score quality by SPL on "
        "the grids, a normalised score on the eye and a success rate in the mazes: an overshoot "
        "of 0.02 does not mean the same on two of them, and a domain whose reads are all higher "
        "would make the pooled rho alone misleading); "
        "*mean within cells*: the same within each (learner, experiment) cell with 3 or more "
        "runs, averaged (learners that differ in both would make the pooled rho alone "
        "misleading); *Spearman (q_hi - level, direct read)*: between where the first snapshot "
        "at or above the level landed and its own geometry, which is what a read at a "
        "checkpoint gives (the reads are at the level, so their rho should be the smaller); "
        f"*share within 0.01*: runs whose read point ({_point(lb)}) is within 0.01 above the "
        "level; *median overshoot*: of the read point; *IQM read / direct*: the IQM of each.",
        "",
        reading_table(lb), "",
        landing_note(), "", landing_table(lb.landing), "",
        "**The re-read with half the snapshots.** Every verdict again from the reads on every "
        "other snapshot (the `_half` columns of `scores.csv`): a verdict that depends on how "
        "densely the policies were kept is no verdict. *Changed*: the verdict's text differs; "
        "*appeared, vanished or turned*: a verdict of knowing more on one read is not the same "
        "verdict on the other; *turned*: it is contradicted there (the other learner knows "
        "more, or the two are within the spread; target: none). Per pair in `reread.csv`.",
        "", reread_table(scopes, reread_rows, _has_spacing(lb)), "",
        _spacing_note(lb, reread_rows), "",
        _landing_note(lb, scopes), "",
        "**The measurement's cost.** *Trial time*: each done trial's wall time (training and "
        "measuring, `trials.csv`); *measurement*: its time spent measuring policies (quality "
        "rollouts on the snapshots and the embeddings); *share*: measurement over trial time; "
        "the last two columns split the measurement by the rows of `results.csv`: quality-only "
        "evaluations (`embedded` 0) and embedded snapshots (rollouts, distances, MDS, "
        "Procrustes).", "",
        cost_table(trials, results), "",
    ])  # fmt: skip
