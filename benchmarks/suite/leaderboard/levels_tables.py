"""The levels report's tables: leaderboard, its README form, experiments.

Each function reads the :class:`~smembed.benchmarks.suite.leaderboard.levels.LevelBoards` (and
the judgments of :mod:`~smembed.benchmarks.suite.leaderboard.verdicts`) and returns markdown:
``leaderboard.md``, ``leaderboard-readme.md`` and ``experiments.md``
(``diagnostics.md``: :mod:`~smembed.benchmarks.suite.leaderboard.diagnostics`).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import BAND, ORACLE, RANDOM, Suite
from smembed.benchmarks.suite.formatting import _ci, _ms
from smembed.benchmarks.suite.leaderboard.levels import LevelBoards
from smembed.benchmarks.suite.leaderboard.metrics import (
    QUALITY_NAMES,
    Board,
    _finite,
    _kinds,
)
from smembed.benchmarks.suite.leaderboard.tables import _pct, _trials, ranked_on
from smembed.benchmarks.suite.leaderboard.verdicts import (
    ALL,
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
    fresh_strata,
)
from smembed.benchmarks.suite.scores import MIN_RUNS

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
