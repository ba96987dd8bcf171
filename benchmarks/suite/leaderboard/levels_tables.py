"""The levels report's tables: leaderboard, its README form, experiments, diagnostics.

Each function reads the :class:`~smembed.benchmarks.suite.leaderboard.levels.LevelBoards` (and
the judgments of :mod:`~smembed.benchmarks.suite.leaderboard.verdicts`) and returns markdown:
``leaderboard.md``, ``leaderboard-readme.md``, ``experiments.md`` and ``diagnostics.md``.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import BAND, ORACLE, RANDOM, Suite
from smembed.benchmarks.suite.formatting import _ci, _ms
from smembed.benchmarks.suite.leaderboard.landing import landing_note, landing_table
from smembed.benchmarks.suite.leaderboard.levels import LevelBoards, read_point
from smembed.benchmarks.suite.leaderboard.metrics import (
    QUALITY_NAMES,
    Board,
    _finite,
    _kinds,
    domain,
)
from smembed.benchmarks.suite.leaderboard.tables import _pct, _trials, ranked_on
from smembed.benchmarks.suite.leaderboard.verdicts import (
    ALL,
    KNOWS,
    NULLS,
    Scope,
    credited,
    flag_text,
    headline,
    reference_scores,
    uncredited,
)
from smembed.benchmarks.suite.reading import (
    MARGIN,
    RULE,
    SPACING_RULE,
    fresh_strata,
    is_embedded,
)
from smembed.benchmarks.suite.scores import MIN_RUNS, _float

SCALE = "1 - E / E_random (0 = random walk on the same starts, 1 = perfect recovery)"


#: How the leaderboard names a learner that ran only where the measure cannot credit knowledge.
ONLY = "only on experiments that cannot credit knowledge: no IQM"


def level_values(suite: Suite, level: str, experiments: Sequence[str] | None = None) -> str:
    """Return a level's value: the most common over the experiments, the others by experiment.

    ``experiments``: those of the run (default: every experiment of the suite).
    """
    exps = suite.experiments if experiments is None else experiments
    values = {e: suite.experiments[e].levels[level] for e in exps
              if level in suite.experiments[e].levels}  # fmt: skip
    if not values:
        return "-"
    common = Counter(values.values()).most_common(1)[0][0]
    others = [f"{e} {v:g}" for e, v in values.items() if v != common]
    return f"{common:g}" + (f" ({', '.join(others)})" if others else "")


def levels_line(lb: LevelBoards) -> str:
    """``below 0.5, competence 0.8 (grid/zigzag 0.9; primary), full 1.0 (eye/small 0.95)``."""
    return ", ".join(
        f"{name} {level_values(lb.suite, name, lb.board.experiments)}"
        + (" (primary)" if name == lb.primary else "")
        for name in lb.levels
    )


def order(board: Board) -> list[str]:
    """Learners grouped by the experiments they are ranked on (most first), by IQM within.

    Two learners ranked on different experiments are in different groups: an IQM over other
    worlds is not a rank, so no learner ranked on fewer experiments comes first by its IQM.
    """
    m = board.measures[0]
    return sorted(
        board.learners,
        key=lambda a: (-len(board.ranked(a)), board.ranked(a), -_finite(board.rows[a][m][0])),
    )


def groups(board: Board) -> dict[str, str]:
    """Learner -> its group's letter (learners ranked on the same experiments share one)."""
    letters: dict[tuple[str, ...], str] = {}
    out = {}
    for a in order(board):
        key = tuple(board.ranked(a))
        if not key:
            out[a] = "-"
            continue
        out[a] = letters.setdefault(key, chr(ord("A") + len(letters)))
    return out


def _reached(lb: LevelBoards, algo: str, level: str) -> str:
    board = lb.boards[level]
    k = sum(board.cell(algo, e).k for e in board.experiments)
    n = sum(board.cell(algo, e).n for e in board.experiments)
    return f"{k}/{n}"


def untrained(
    lb: LevelBoards, algos: str | set[str], experiments: Sequence[str] | None = None
) -> tuple[float, float, float]:
    """IQM (95 % interval) of the untrained policies' geometry of ``algos`` over their runs."""
    from smembed.benchmarks.suite.stats import iqm_interval

    m, names = lb.measure, {algos} if isinstance(algos, str) else algos
    exps = lb.board.experiments if experiments is None else experiments
    tasks = [[s[f"start_score_{m}"] for s in lb.reads if s["algo"] in names
              and s["experiment"] == e] for e in exps]  # fmt: skip
    return iqm_interval([t for t in tasks if t], reps=lb.reps)


def leaderboard(
    lb: LevelBoards,
    scopes: Sequence[Scope],
    flags: Mapping[str, Any],
    shown: LevelBoards | None = None,
) -> str:
    """Return ``leaderboard.md``: learners, the references, the margin and the rule.

    ``shown``: ``credited(lb, flags)`` when the caller has it (the IQMs the table shows).
    """
    from smembed.benchmarks.common.tables import markdown_table

    everywhere, lb = lb, shown or credited(lb, flags)
    board, m, p = lb.board, lb.measure, lb.primary
    others = [level for level in lb.levels if level != p]
    header = ["learner", "group", f"IQM geometry at {p} ({m}) [95% CI]",
              *(f"IQM at {level} [95% CI]" for level in others),
              *(f"reached {level}" for level in lb.levels), f"ranked on (at {p})",
              "untrained policy [95% CI]", "trials"]  # fmt: skip
    letter, idle, only = groups(board), not_run(everywhere.board), uncredited(everywhere, flags)
    body = []
    for a in order(board):
        name = (a if board.rows[a]["ranked"] else f"{a} (not run: no done trial)"
                if a in idle else f"{a} ({ONLY})" if a in only
                else f"{a} (not ranked at {p}: too few runs)")  # fmt: skip
        body.append(
            [name, letter[a], _ci(*board.rows[a][m]),
             *(_ci(*lb.boards[level].rows[a][m]) for level in others),
             *(_reached(lb, a, level) for level in lb.levels), ranked_on(board, a),
             _ci(*untrained(lb, a)), _trials(board.status.get(a, {}))]
        )  # fmt: skip
    every = next(s for s in scopes if s.name == ALL)
    note = [
        f"Geometry: {SCALE}, read where each run's quality first reaches each level "
        f"({levels_line(lb)}), IQM over the runs that reached it on the experiments where a "
        f"learner has at least {MIN_RUNS} such runs (ranked on; other levels: over their own "
        "ranked experiments). *Reached*: runs that reached the level of the done runs.",
        "",
        "**Order.** Rows are grouped by the experiments a learner is ranked on at "
        f"{p} (group A: the most), by IQM within a group. Learners of different groups are "
        "averaged over different worlds: their order is not a ranking. Who knows more "
        "geometry is the pairs table's (shared experiments only); by it, "
        + headline(every, p)
        + ".",
    ]
    if flags:
        note += ["", "**Cannot credit knowledge** (left out of every IQM here and of every "
                 "verdict; their numbers are in `experiments.md`): "
                 + "; ".join(flag_text(e, f) for e, f in flags.items()) + "."]  # fmt: skip
    refs = references(lb)
    return "\n".join([markdown_table(header, body), "", *note, "", refs, "",
                      f"*Margin:* {MARGIN}", "", f"*Rule:* {RULE}"])  # fmt: skip


def references(lb: LevelBoards) -> str:
    """Return the references' table: random walk, oracle, band, fresh starts, nulls, untrained."""
    from smembed.benchmarks.common.tables import markdown_table
    from smembed.benchmarks.suite.stats import band_spread

    board, m = lb.board, lb.measure
    kinds = _kinds(board)
    header = ["reference", f"geometry ({m}) at its own quality [95% CI or 5-95 %]",
              *(f"quality: {QUALITY_NAMES.get(k, k)}" for k in kinds), "what it is"]  # fmt: skip
    body = []
    what = {
        RANDOM: "the random walk: geometry 0 by construction (the scale's 0)",
        ORACLE: "reads the true pose; on the trials' own starts",
        BAND: f"{lb.suite.band} optimal policies with random tie-breaks per seed: 5-95 % of "
        "the IQM a learner made of them would get",
    }
    for ref in (RANDOM, ORACLE, BAND):
        if ref in board.rows:
            r = board.rows[ref]
            quality = [_ci(*r[f"quality_{k}"]) for k in kinds]
            body.append([ref, _ci(*r[m]), *quality, what[ref]])
    strata = fresh_strata(lb.reads, m, board.experiments)
    if strata:
        fresh = band_spread(strata, reps=max(lb.reps, 200))
        body.append(["oracle on fresh starts (experiments with drawn starts)", _ci(*fresh),
                     *(["-"] * len(kinds)),
                     "the oracle on other draws of starts: 5-95 % of its IQM (the "
                     "measurement's own spread)"])  # fmt: skip
    for null in sorted({s["algo"] for s in lb.reads if s["algo"] in NULLS}):
        body.append(_null_row(lb, null, kinds))
    body.append(_untrained_row(lb, kinds))
    return markdown_table(header, body)


def _null_row(lb: LevelBoards, null: str, kinds: Mapping[str, list[str]]) -> list[Any]:
    from smembed.benchmarks.suite.stats import iqm_interval

    m = lb.measure
    runs = [s for s in lb.reads if s["algo"] == null]
    geo = iqm_interval(
        [
            [s[f"final_score_{m}"] for s in runs if s["experiment"] == e]
            for e in lb.board.experiments
        ],
        reps=lb.reps,
    )
    qual = [
        _ci(*iqm_interval([[s["quality"] for s in runs if s["experiment"] == e] for e in exps],
                          reps=lb.reps))
        for exps in kinds.values()
    ]  # fmt: skip
    return [null, _ci(*geo), *qual, "a null model: a fixed random smooth map from the "
            "observation to an action (no goal knowledge)"]  # fmt: skip


def _untrained_row(lb: LevelBoards, kinds: Mapping[str, list[str]]) -> list[Any]:
    from smembed.benchmarks.suite.stats import iqm_interval

    learners = set(lb.board.learners)
    runs = [s for s in lb.reads if s["algo"] in learners]
    qual = [
        _ci(*iqm_interval([[s["start_quality"] for s in runs if s["experiment"] == e]
                           for e in exps], reps=lb.reps))
        for exps in kinds.values()
    ]  # fmt: skip
    return ["untrained policies (every learner)", _ci(*untrained(lb, learners)), *qual,
            "null models: each learner's snapshot 0, before any training"]  # fmt: skip


def compact(
    lb: LevelBoards, flags: Mapping[str, Any] | None = None, shown: LevelBoards | None = None
) -> str:
    """Return ``leaderboard-readme.md``: the README's short form, as long as v2's.

    Rows grouped as in :func:`order` (the ``ranked on`` column shows the groups), over the
    experiments that can credit knowledge (``flags``: those that cannot; ``shown``:
    :func:`credited`'s view when the caller has it);
    the verdicts are the summary's (the README is short: ``tests/test_docs.py`` holds it under
    12 KB).
    """
    from smembed.benchmarks.common.tables import markdown_table

    flags = flags or {}
    idle, only = not_run(lb.board), uncredited(lb, flags)
    lb = shown or credited(lb, flags)
    board, m, p = lb.board, lb.measure, lb.primary
    body = [[a, _ci(*board.rows[a][m]), _reached(lb, a, p), ranked_on(board, a, "/", short=True)]
            for a in order(board) if a not in idle and a not in only]  # fmt: skip
    if BAND in board.rows:
        body.append(["optimal-policy band (5-95 %)", _ci(*board.rows[BAND][m]), "-", "-"])
    header = ["learner", f"IQM geometry at {p} [95% CI]", "reached", "ranked on"]
    note = (
        "Grouped by experiments ranked on, by IQM within a group (no order across groups); "
        "who knows more: the report's pairs."
    )
    if flags:
        note += f" Left out (cannot credit knowledge): {', '.join(flags)}"
        note += f"; run only there: {', '.join(only)}." if only else "."
    if idle:
        note += f" Skipped on every experiment: {', '.join(idle)}."
    return markdown_table(header, body) + "\n\n" + note


def not_run(board: Board) -> list[str]:
    """Learners without a done run on any experiment (every trial of theirs skipped or failed)."""
    return [a for a in board.learners if not any(board.cell(a, e).n for e in board.experiments)]


# -- experiments.md ------------------------------------------------------------------------------
def _bracket_width(lb: LevelBoards, algo: str, e: str, level: str) -> float:
    widths = [s[f"q_hi_{level}"] - s[f"q_lo_{level}"] for s in lb.reads
              if s["algo"] == algo and s["experiment"] == e and s[f"reached_{level}"]]  # fmt: skip
    w = np.array([x for x in widths if math.isfinite(x)])
    return float(np.median(w)) if w.size else math.nan


def _cell_line(lb: LevelBoards, algo: str, e: str) -> list[Any]:
    m, line = lb.measure, [algo]
    for level in lb.levels:
        c = lb.boards[level].cell(algo, e)
        iqm = _ci(*_cell_iqm(c.scores[m], lb.reps)) if c.k else "-"
        line.append(f"{iqm} ({c.rate()}{'' if c.ranked or not c.k else ', too few'})")
        steps = np.array([s for s in c.steps if math.isfinite(s)])
        line.append(f"{np.median(steps):,.0f}" if steps.size else "never")
        w = _bracket_width(lb, algo, e, level)
        line.append(f"{w:.3f}" if math.isfinite(w) else "-")
    runs = [s for s in lb.reads if s["algo"] == algo and s["experiment"] == e]
    line.append(_ms([s[f"start_score_{m}"] for s in runs]))
    line.append(_ms([s[f"final_score_{m}"] for s in runs]))
    return line


def _cell_iqm(values: Sequence[float], reps: int) -> tuple[float, float, float]:
    from smembed.benchmarks.suite.stats import iqm_interval

    return iqm_interval([list(values)], reps=reps)


def _reference_table(lb: LevelBoards, e: str) -> str:
    from smembed.benchmarks.common.tables import markdown_table

    m, body = lb.measure, []
    for ref, what in ((RANDOM, "geometry 0 by construction"), (ORACLE, "the trials' starts"),
                      (BAND, "draws: median [5 %, 95 %]")):  # fmt: skip
        scores = reference_scores(lb.reads, e, ref, m)
        if scores:  # the quality of the same runs: every seed's; the oracle's on its own starts
            qs = [s["quality"] for s in lb.reads if s["experiment"] == e and s["algo"] == ref
                  and (ref != ORACLE or s.get("draw", "") == "")]  # fmt: skip
            geo = _pct(scores) if ref == BAND else _ms(scores)
            body.append([ref, geo, _ms(qs), what])
    fresh = [x for s in fresh_strata(lb.reads, m, [e]) for x in s]
    if fresh:
        body.append(["oracle on fresh starts", _pct(fresh), "-", "draws: median [5 %, 95 %]"])
    for null in sorted({s["algo"] for s in lb.reads if s["algo"] in NULLS}):
        runs = [s for s in lb.reads if s["algo"] == null and s["experiment"] == e]
        if runs:
            body.append([null, _ms([s[f"final_score_{m}"] for s in runs]),
                         _ms([s["quality"] for s in runs]), "null model"])  # fmt: skip
    return markdown_table(["reference", f"geometry ({m})", "quality", "note"], body)


def experiments_md(lb: LevelBoards, flags: Mapping[str, Any]) -> str:
    """Return ``experiments.md``: per experiment and level, each learner's reads; references."""
    from smembed.benchmarks.common.tables import markdown_table

    m, parts = lb.measure, []
    header = ["learner"]
    for level in lb.levels:
        header += [f"IQM at {level} (reached)", f"median steps to {level}",
                   f"bracket width at {level}"]  # fmt: skip
    header += ["untrained policy", "final policy"]
    for e in lb.board.experiments:
        exp = lb.suite.experiments[e]
        levels = ", ".join(f"{k} {v:g}" for k, v in exp.levels.items())
        mg, by = lb.margin([e])
        desc = f" ({exp.description})" if exp.description else ""
        lines = [f"#### {e}{desc}", "",
                 f"`{exp.env}` {exp.env_kwargs}; quality `{exp.quality}`; levels {levels}; "
                 f"margin here {mg:.3f} (set by the {by})."]  # fmt: skip
        if e in flags:
            lines += ["", f"**{flag_text(e, flags[e])}**: no verdict is drawn here."]
        body = [_cell_line(lb, a, e) for a in lb.board.learners if lb.board.cell(a, e).n]
        body += [[f"{a} (skipped: {why})"] + [""] * (len(header) - 1)
                 for (a, x), why in lb.board.skipped.items() if x == e]  # fmt: skip
        lines += ["", markdown_table(header, body), "", _reference_table(lb, e)]
        parts.append("\n".join(lines))
    note = (
        f"Geometry ({m}): {SCALE}. *IQM at a level*: over the runs that reached it (k/n of the "
        f"done runs; ranked from {MIN_RUNS}); *median steps*: the timesteps of the first "
        "snapshot at or above the level (LSPI: its budget of samples); *bracket width*: the "
        "median quality between the last snapshot below the level and the first at or above "
        "it (how far the read is interpolated); *untrained* and *final policy*: mean ± sd of "
        "snapshot 0's and the last snapshot's geometry over the seeds."
    )
    return note + "\n\n" + "\n\n".join(parts)


# -- diagnostics.md ------------------------------------------------------------------------------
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
        "runs together (target |rho| <= 0.15: where a snapshot landed should not move the read); "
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
        "**The measurement's cost.** *Trial time*: each done trial's wall time (training and "
        "measuring, `trials.csv`); *measurement*: its time spent measuring policies (quality "
        "rollouts on the snapshots and the embeddings); *share*: measurement over trial time; "
        "the last two columns split the measurement by the rows of `results.csv`: quality-only "
        "evaluations (`embedded` 0) and embedded snapshots (rollouts, distances, MDS, "
        "Procrustes).", "",
        cost_table(trials, results), "",
    ])  # fmt: skip
