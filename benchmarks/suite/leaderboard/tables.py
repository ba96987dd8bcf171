"""The competence-format report's tables: leaderboard, competence rates, experiments, CSVs.

``leaderboard.md`` and its README form (``leaderboard-readme.md``), the competence rates and the
per-experiment tables (``experiments.md``), and ``scores.csv``, ``competence.csv`` and
``improvement.csv``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import BAND, ORACLE, RANDOM
from smembed.benchmarks.suite.formatting import _ci, _ms
from smembed.benchmarks.suite.leaderboard.metrics import (
    QUALITY_NAMES,
    Board,
    Cell,
    _finite,
    _kinds,
)
from smembed.benchmarks.suite.scores import MIN_RUNS


def _label(ref: str, board: Board) -> str:
    if ref == RANDOM:
        return "random (reference: geometry 0 by construction)"
    if ref == ORACLE:
        return "oracle (reference: competent by construction)"
    n = board.suite.band
    return f"optimal-policy band (reference, {n} tie-break draws per seed: median [5 %, 95 %])"


def leaderboard(board: Board) -> str:
    """Return ``leaderboard.md``: learners by IQM geometry at competence, then the references."""
    from smembed.benchmarks.common.tables import markdown_table

    ms, kinds = board.measures, _kinds(board)
    header = [
        "learner",
        f"IQM geometry at competence ({ms[0]}) [95% CI]",
        "IQM geometry final [95% CI]",
        *(f"IQM geometry at competence ({m}) [95% CI]" for m in ms[1:]),
        "competent runs",
        "ranked on",
        "mean rank",
        *(f"IQM quality: {QUALITY_NAMES.get(k, k)} [95% CI]" for k in kinds),
        "trials",
    ]
    order = sorted(board.learners, key=lambda a: -_finite(board.rows[a][ms[0]][0]))

    def line(name: str, algo: str, ranked: str, rank: str) -> list[Any]:
        r = board.rows[algo]
        return [
            name,
            _ci(*r[ms[0]]),
            _ci(*r[f"final_{ms[0]}"]),
            *(_ci(*r[m]) for m in ms[1:]),
            f"{r['k']} of {r['n']}",
            ranked,
            rank,
            *(_ci(*r[f"quality_{k}"]) for k in kinds),
            _trials(board.status.get(algo, {}), board.failed.get(algo) if r["n"] else None),
        ]

    body = []
    for a in order:
        r = board.rows[a]
        ranked = ranked_on(board, a)
        rank = f"{r['mean_rank']:.2f}" if math.isfinite(r["mean_rank"]) else "-"
        why = "not ranked: too few runs" if r["n"] else "not run: skipped everywhere"
        if not r["n"] and a in board.failed:
            why = f"failed: {board.failed[a]}"
        body.append(line(a if r["ranked"] else f"{a} ({why})", a, ranked, rank))
    for ref in (RANDOM, ORACLE, BAND):
        if ref in board.rows:
            body.append(line(_label(ref, board), ref, "-", "-"))
    note = (
        f"Geometry: 1 - E / E_random (0 = random walk on the same starts, 1 = perfect recovery), "
        f"over the competent runs of the experiments where a learner has at least {MIN_RUNS}; "
        "the band's interval is the 5-95 % range of the IQM a learner made of optimal policies "
        "with random tie-breaks would get."
    )
    return markdown_table(header, body) + "\n\n" + note


def compact(board: Board) -> str:
    """Return ``leaderboard-readme.md``: the README's short form of the leaderboard."""
    from smembed.benchmarks.common.tables import markdown_table

    m = board.measures[0]
    order = sorted(board.learners, key=lambda a: -_finite(board.rows[a][m][0]))
    body = [
        [a if board.rows[a]["n"] or a not in board.failed else f"{a} (failed: {board.failed[a]})",
         _ci(*board.rows[a][m]), f"{board.rows[a]['k']}/{board.rows[a]['n']}",
         ranked_on(board, a, "/", short=True)]
        for a in order
    ]  # fmt: skip
    if BAND in board.rows:
        body.append(["optimal-policy band (5-95 %)", _ci(*board.rows[BAND][m]), "-", "-"])
    header = ["learner", f"geometry at competence ({m}) [95% CI]", "competent", "ranked on"]
    note = (
        "Rows over different worlds (ranked on) are not an ordering; the summary's pairs "
        "table compares learners on shared ones."
    )
    return markdown_table(header, body) + "\n\n" + note


def ranked_on(board: Board, algo: str, of: str = " of ", short: bool = False) -> str:
    """Where ``algo`` is ranked, per domain (the experiment name before its ``/``).

    ``"grid 5 of 5, eye 0 of 3, maze 1 of 1"``: the leaderboard's IQMs are over these
    experiments, so two rows are over different worlds unless their domains and counts agree.
    ``short``: only the domains where it is ranked somewhere (all when it is ranked nowhere).
    """
    groups: dict[str, list[int]] = {}
    for e in board.experiments:
        c = board.cell(algo, e)
        if c.n:  # done runs there
            g = groups.setdefault(e.split("/")[0], [0, 0])
            g[0] += int(c.ranked)
            g[1] += 1
    if short and any(k for k, _ in groups.values()):
        groups = {d: g for d, g in groups.items() if g[0]}
    return ", ".join(f"{d} {k}{of}{n}" for d, (k, n) in groups.items()) or "-"


def _trials(status: dict[str, int], error: str | None = None) -> str:
    done = f"{status.get('done', 0)} done"
    why = f" ({error})" if error else ""
    return done + "".join(
        f", {status[k]} {k}" + (why if k == "failed" else "")
        for k in ("skipped", "failed")
        if status.get(k)
    )


def competence_rates(board: Board) -> str:
    """Return the competence-rate table: competent runs k/n per learner and experiment."""
    from smembed.benchmarks.common.tables import markdown_table

    body = []
    for a in board.learners:
        line = [a]
        for e in board.experiments:
            c = board.cell(a, e)
            if (a, e) in board.skipped and not c.n:
                line.append("skipped")
            elif not c.n:
                line.append("-")
            else:
                line.append(c.rate() + ("" if c.ranked else " (too few runs)"))
        body.append(line)
    return markdown_table(["learner", *board.experiments], body)


def _steps(c: Cell, budget: int | None) -> str:
    if not c.steps:
        return f"never (censored at {budget:,})" if budget else "never"
    s = np.array(c.steps)
    text = f"{np.median(s):,.0f} [{s.min():,.0f}-{s.max():,.0f}]"
    return text + (f", {c.n - c.k} censored" if c.n > c.k else "")


def _reference_rows(board: Board, e: str) -> list[list[str]]:
    """Return the rows of experiment ``e``'s references (random, oracle, band) in its table."""
    ms = board.measures
    body = []
    for ref in (RANDOM, ORACLE, BAND):
        if (ref, e) not in board.refs:
            continue
        c = board.refs[(ref, e)]
        ss = [s for s in board.scores if s["algo"] == ref and s["experiment"] == e]
        if ref == BAND:
            cols = [_pct(c.scores[m]) for m in ms] * 2
        else:
            cols = [_ms(c.scores[m]) for m in ms] * 2
        body.append(
            [ref, c.rate(), "-", *cols, _ms(c.quality),
             *(_ms([s[f"final_{m}"] for s in ss]) for m in ms), *([""] * len(ms)), "reference"]
        )  # fmt: skip
    return body


def experiment_tables(board: Board) -> str:
    """Return ``experiments.md``: per experiment, every cell and the band."""
    from smembed.benchmarks.common.tables import markdown_table

    ms = board.measures
    parts = []
    for w in board.worlds:
        e = w["experiment"]
        exp = board.suite.experiments[e]
        header = ["learner", "competent", "steps to competence (median [range])",
                  *(f"{m} at competence" for m in ms), *(f"{m} final" for m in ms),
                  f"final {exp.quality}", *(f"final error {m}" for m in ms),
                  *(f"AUC {m}" for m in ms), "against the best"]  # fmt: skip
        verdicts = {c["y"]: c for c in w["against"]}
        body = []
        for a in board.learners:
            c = board.cell(a, e)
            if not c.n:
                if (a, e) in board.skipped:
                    body.append([a, "skipped: " + board.skipped[(a, e)]] + [""] * (len(header) - 2))
                continue
            ss = [s for s in board.scores if s["algo"] == a and s["experiment"] == e]
            budget = max((s["budget"] for s in ss), default=0)
            if not c.ranked:
                against = "too few runs"
            elif a == w.get("best"):
                against = "best"
            else:
                v = verdicts[a]
                against = f"{v['verdict'].replace('X knows more', 'below')} (P = {_ci(*v['p'])})"
            body.append(
                [a, c.rate(), _steps(c, budget),
                 *(_ms(c.scores[m]) for m in ms), *(_ms(c.final[m]) for m in ms),
                 _ms(c.quality), *(_ms([s[f"final_{m}"] for s in ss]) for m in ms),
                 *(_ms([s[f"auc_{m}"] for s in ss]) for m in ms), against]
            )  # fmt: skip
        body.extend(_reference_rows(board, e))
        desc = f" ({exp.description})" if exp.description else ""
        rule = f"competent: {exp.quality} >= {exp.competence:g}"
        band = (
            f"; the optimal-policy band's 5-95 % width here: {w['band_width']:.3f}"
            if math.isfinite(w["band_width"])
            else ""
        )
        parts.append(
            f"#### {e}{desc}\n\n`{exp.env}` {exp.env_kwargs}; {rule}{band}\n\n"
            + markdown_table(header, body)
        )
    return "\n\n".join(parts)


def _pct(values: list[float]) -> str:
    v = np.array([x for x in values if math.isfinite(x)])
    if not v.size:
        return "-"
    lo, med, hi = np.percentile(v, [5, 50, 95])
    return f"{med:.3f} [{lo:.3f}, {hi:.3f}]"


def _write_csvs(folder: Path, board: Board) -> list[Path]:
    from smembed.benchmarks.common.tables import write_csv

    rates = [
        {"algo": a, "experiment": e, "competent": c.k, "runs": c.n, "ranked": c.ranked,
         "skipped": board.skipped.get((a, e), "")}
        for a in board.learners for e in board.experiments
        for c in [board.cell(a, e)]
    ]  # fmt: skip
    empty = {"x": "", "y": "", "p_x_better": None}
    return [
        write_csv(folder / "scores.csv", board.scores),
        write_csv(folder / "competence.csv", rates or [{"algo": ""}]),
        write_csv(folder / "improvement.csv", board.pairs or [empty]),
    ]
