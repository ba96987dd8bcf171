"""The report of a competence-format suite (geometry-v1): geometry at matched competence.

Everything is computed here, at report time, from the rows of ``results.csv`` (so a finished run
is re-reported by newer code): the per-run scores (:func:`scores.competence_table`), then per
(learner, experiment) *cell* the competent runs, and per learner the aggregates:

- a cell is **ranked** when it has at least :data:`scores.MIN_RUNS` competent runs; a cell with
  fewer shows its numbers but gets no rank and no verdict ("too few runs");
- the **geometry score** ``1 - E / E_random`` (0 = random walk on the same starts, 1 = perfect
  recovery) is aggregated (IQM over experiments x seeds, stratified bootstrap 95 % intervals)
  over the competent runs of ranked cells only: at competence (primary), at the final checkpoint
  (second column), for every measure of the suite (the first is primary);
- **quality** is aggregated per kind (SPL on grids, the normalised score elsewhere), never
  across kinds;
- the **optimal-policy band** (the ``optimal`` reference: optimal policies with random
  tie-breaks on the same starts) is the 5-95 % range of the IQM a learner made of those draws
  would get (:func:`stats.band_spread`) over the same experiments; per experiment, the 5-95 % of
  its draws. A difference between two learners smaller than that width is "within the
  optimal-policy spread".

The verdict follows :data:`CRITERION`, fixed here before any geometry-v1 result was seen.
Files: ``scores.csv``, ``leaderboard.md`` (and its short form for the README,
``leaderboard-readme.md``), ``experiments.md``, ``competence.csv``,
``improvement.csv``, ``iqm.png``, ``profiles.png``, ``heatmap.png``, ``steps.png``,
``example.md`` (a worked example for ``docs/suite.md``) and ``summary.md``.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import BAND, ORACLE, RANDOM, REFERENCES, Suite
from smembed.benchmarks.suite.report import _ci, _ms
from smembed.benchmarks.suite.scores import MIN_RUNS

CRITERION = (
    "Declared before any geometry-v1 result was seen: X knows more geometry than Y (at matched "
    f"competence) where both have at least {MIN_RUNS} competent runs on the experiments "
    "compared, the 95 % interval of P(X > Y) lies above 0.5, and the IQM difference is at "
    "least the optimal-policy band's 5-95 % width there; a difference smaller than that width "
    "is within the optimal-policy spread; anything else is not told apart. A learner is slow "
    "and still knows more on an experiment when it knows more (as above) than the learner "
    "with the fewest median steps to competence there."
)
#: Names of the quality kinds, per domain (never averaged together).
QUALITY_NAMES = {
    "optimality": "SPL",
    "normalized_score": "normalised score",
    "success_rate": "success rate",
    "mean_score": "mean score (raw)",
}
#: Thresholds of the performance profiles.
TAUS = np.linspace(-0.25, 1.05, 53)


@dataclass
class Cell:
    """One (learner, experiment): its done runs and, of those, the competent ones."""

    n: int = 0
    k: int = 0
    scores: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    final: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    steps: list[float] = field(default_factory=list)
    quality: list[float] = field(default_factory=list)

    @property
    def ranked(self) -> bool:
        """Enough competent runs for a rank and a verdict."""
        return self.k >= MIN_RUNS

    def rate(self) -> str:
        """``k/n``."""
        return f"{self.k}/{self.n}"


@dataclass
class Board:
    """Everything the v1 report shows, computed once."""

    suite: Suite
    scores: list[dict[str, Any]]
    experiments: list[str]
    learners: list[str]
    cells: dict[tuple[str, str], Cell]
    band: dict[str, dict[str, dict[int, list[float]]]]
    """experiment -> measure -> seed -> the draws' scores."""
    refs: dict[tuple[str, str], Cell]
    skipped: dict[tuple[str, str], str]
    reps: int
    status: dict[str, dict[str, int]] = field(default_factory=dict)
    """Algorithm -> trials per status (done, skipped, failed)."""
    rows: dict[str, dict[str, Any]] = field(default_factory=dict)
    pairs: list[dict[str, Any]] = field(default_factory=list)
    worlds: list[dict[str, Any]] = field(default_factory=list)

    @property
    def measures(self) -> tuple[str, ...]:
        """The scored measures (the first is primary)."""
        return self.suite.measures

    def ranked(self, algo: str) -> list[str]:
        """Experiments where ``algo`` has enough competent runs."""
        return [e for e in self.experiments if self.cell(algo, e).ranked]

    def cell(self, algo: str, experiment: str) -> Cell:
        """Return the cell (empty when the learner did not run there)."""
        return self.cells.get((algo, experiment), Cell())

    def tasks(self, algo: str, m: str, experiments: list[str], final: bool = False) -> list[Any]:
        """Competent runs' scores per experiment (the strata of the bootstrap)."""
        pick = "final" if final else "scores"
        return [np.array(getattr(self.cell(algo, e), pick)[m]) for e in experiments]

    def band_strata(self, m: str, experiments: list[str]) -> list[list[float]]:
        """Return the band's draws per (experiment, seed) on ``experiments``."""
        return [d for e in experiments for d in self.band.get(e, {}).get(m, {}).values()]

    def band_width(self, m: str, experiments: list[str]) -> float:
        """Return the 5-95 % width of the band's IQM over ``experiments`` x seeds.

        The IQM a learner made of optimal policies with random tie-breaks would get, with one
        run per (experiment, seed) as a learner has (:func:`stats.band_spread`): the yardstick
        for a difference between two learners' IQMs over the same experiments.
        """
        from smembed.benchmarks.suite.stats import band_spread

        _, lo, hi = band_spread(self.band_strata(m, experiments), reps=max(self.reps, 200))
        return hi - lo


def build(scores: list[dict[str, Any]], trials: dict[str, Any], suite: Suite, reps: int) -> Board:
    """Group the per-run scores into cells, the band and the references."""
    experiments = [e for e in suite.experiments if any(s["experiment"] == e for s in scores)]
    seen = dict.fromkeys(s["algo"] for s in scores)
    seen.update(dict.fromkeys(t["algo"] for t in trials.values()))
    learners = [a for a in seen if a not in REFERENCES]
    cells: dict[tuple[str, str], Cell] = {}
    refs: dict[tuple[str, str], Cell] = {}
    band: dict[str, dict[str, dict[int, list[float]]]] = defaultdict(
        lambda: defaultdict(lambda: defaultdict(list))
    )
    for s in scores:
        key = (s["algo"], s["experiment"])
        c = (refs if s["algo"] in REFERENCES else cells).setdefault(key, Cell())
        c.n += 1
        c.quality.append(s["quality"])
        if s["algo"] == BAND:
            for m in suite.measures:
                band[s["experiment"]][m][s["seed"]].append(s[f"score_{m}"])
        if s["competent"] or s["algo"] in REFERENCES:
            c.k += int(bool(s["competent"]))
            for m in suite.measures:
                c.scores[m].append(s[f"score_{m}"])
                c.final[m].append(s[f"final_score_{m}"])
            if s["competent"]:
                c.steps.append(s["steps_to_competence"])
    skipped = {
        (t["algo"], t["experiment"]): t.get("reason") or "skipped"
        for t in trials.values()
        if t.get("status") == "skipped"
    }
    status: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for t in trials.values():
        status[t["algo"]][t.get("status", "")] += 1
    return Board(suite, scores, experiments, learners, cells, band, refs, skipped, reps, status)


# -- aggregates ----------------------------------------------------------------------------------
def aggregate(board: Board) -> None:
    """Fill ``board.rows`` (per learner and reference), ``board.pairs`` and ``board.worlds``."""
    from scipy.stats import rankdata

    from smembed.benchmarks.suite.stats import band_spread, iqm_interval

    reps, ms = board.reps, board.measures
    kinds = _kinds(board)
    ranks: dict[str, list[float]] = defaultdict(list)
    for e in board.experiments:
        present = [a for a in board.learners if board.cell(a, e).ranked]
        if len(present) >= 2:
            values = [-_iqm(board.cell(a, e).scores[ms[0]]) for a in present]
            for a, r in zip(present, rankdata(values), strict=True):
                ranks[a].append(float(r))
    for a in board.learners:
        ranked = board.ranked(a)
        row: dict[str, Any] = {
            "k": sum(board.cell(a, e).k for e in board.experiments),
            "n": sum(board.cell(a, e).n for e in board.experiments),
            "ranked": len(ranked),
            "ran": sum(1 for e in board.experiments if board.cell(a, e).n),
            "mean_rank": float(np.mean(ranks[a])) if ranks.get(a) else math.nan,
        }
        for m in ms:
            row[m] = iqm_interval(board.tasks(a, m, ranked), reps=reps)
            row[f"final_{m}"] = iqm_interval(board.tasks(a, m, ranked, final=True), reps=reps)
        for kind, exps in kinds.items():
            qs = [np.array(board.cell(a, e).quality) for e in exps]
            row[f"quality_{kind}"] = iqm_interval(qs, reps=reps)
        board.rows[a] = row
    for ref in (RANDOM, ORACLE, BAND):
        cells = [board.refs[(ref, e)] for e in board.experiments if (ref, e) in board.refs]
        if not cells:
            continue
        row = {"k": sum(c.k for c in cells), "n": sum(c.n for c in cells), "ran": len(cells)}
        present = [e for e in board.experiments if (ref, e) in board.refs]
        for m in ms:
            if ref == BAND:  # the band: 5-95 % of a draws-made learner's IQM
                row[m] = band_spread(board.band_strata(m, present), reps=max(reps, 200))
            else:
                row[m] = iqm_interval(
                    [np.array(board.refs[(ref, e)].scores[m]) for e in present], reps=reps
                )
            row[f"final_{m}"] = row[m]
        for kind, exps in kinds.items():
            qs = [np.array(board.refs[(ref, e)].quality) for e in exps if (ref, e) in board.refs]
            row[f"quality_{kind}"] = iqm_interval(qs, reps=reps)
        board.rows[ref] = row
    board.pairs = _pairs(board)
    board.worlds = _worlds(board)


def _iqm(values: Any) -> float:
    from smembed.benchmarks.suite.stats import iqm

    v = np.asarray(values, dtype=float)
    return iqm(v[np.isfinite(v)])


def _kinds(board: Board) -> dict[str, list[str]]:
    kinds: dict[str, list[str]] = defaultdict(list)
    for e in board.experiments:
        kinds[board.suite.experiments[e].quality].append(e)
    return dict(kinds)


def _judge(p: float, lo: float, diff: float, width: float) -> str:
    """Return the verdict of :data:`CRITERION` for one comparison (X against Y)."""
    if not math.isfinite(p):
        return "too few runs"
    if math.isfinite(width) and abs(diff) < width:
        return "within the optimal-policy spread"
    if lo > 0.5 and diff > 0:
        return "X knows more"
    return "not told apart"


def _pairs(board: Board) -> list[dict[str, Any]]:
    from smembed.benchmarks.suite.stats import probability_of_improvement

    m = board.measures[0]
    order = sorted(board.learners, key=lambda a: -_finite(board.rows[a][m][0]))
    out = []
    for i, a in enumerate(order):
        for b in order[i + 1 :]:
            common = [e for e in board.experiments if e in board.ranked(a) and e in board.ranked(b)]
            if not common:
                continue
            x, y = board.tasks(a, m, common), board.tasks(b, m, common)
            p, lo, hi = probability_of_improvement(x, y, reps=board.reps)
            diff = _iqm(np.concatenate(x)) - _iqm(np.concatenate(y))
            width = board.band_width(m, common)
            verdict = _judge(p, lo, diff, width)
            if verdict == "not told apart" and hi < 0.5 and diff < 0:
                verdict = "Y knows more"
            out.append(
                {"x": a, "y": b, "p_x_better": p, "low": lo, "high": hi, "iqm_difference": diff,
                 "band_width": width, "verdict": verdict, "experiments": len(common)}
            )  # fmt: skip
    return out


def _finite(v: float) -> float:
    return v if math.isfinite(v) else -math.inf


def _worlds(board: Board) -> list[dict[str, Any]]:
    """Per experiment: the best ranked learner against each other one, and steps vs geometry."""
    from scipy.stats import spearmanr

    from smembed.benchmarks.suite.stats import probability_of_improvement

    m = board.measures[0]
    out = []
    for e in board.experiments:
        ranked = [a for a in board.learners if board.cell(a, e).ranked]
        entry: dict[str, Any] = {"experiment": e, "ranked": ranked, "against": []}
        width = board.band_width(m, [e])
        entry["band_width"] = width
        if ranked:
            iqms = {a: _iqm(board.cell(a, e).scores[m]) for a in ranked}
            best = max(ranked, key=lambda a: _finite(iqms[a]))
            entry["best"], entry["iqm"] = best, iqms
            for b in ranked:
                if b == best:
                    continue
                x, y = (
                    [np.array(board.cell(best, e).scores[m])],
                    [np.array(board.cell(b, e).scores[m])],
                )
                p, lo, hi = probability_of_improvement(x, y, reps=board.reps)
                entry["against"].append(
                    {"y": b, "p": (p, lo, hi), "diff": iqms[best] - iqms[b],
                     "verdict": _judge(p, lo, iqms[best] - iqms[b], width)}
                )  # fmt: skip
            medians = {a: float(np.median(board.cell(a, e).steps)) for a in ranked}
            fastest = min(ranked, key=lambda a: medians[a])
            entry["fastest"], entry["median_steps"] = fastest, medians
            steps = np.concatenate([board.cell(a, e).steps for a in ranked])
            geo = np.concatenate([board.cell(a, e).scores[m] for a in ranked])
            ok = np.isfinite(steps) & np.isfinite(geo)
            rho = math.nan
            if ok.sum() >= 3 and np.ptp(steps[ok]) > 0 and np.ptp(geo[ok]) > 0:
                rho = float(spearmanr(steps[ok], geo[ok]).statistic)
            entry["spearman"], entry["n_runs"] = rho, int(ok.sum())
            slow = next((c for c in entry["against"] if c["y"] == fastest), None)
            entry["slow_knows_more"] = (
                best != fastest and slow is not None and slow["verdict"] == "X knows more"
            )
        out.append(entry)
    return out


# -- tables --------------------------------------------------------------------------------------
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
            _trials(board.status.get(algo, {})),
        ]

    body = []
    for a in order:
        r = board.rows[a]
        ranked = ranked_on(board, a)
        rank = f"{r['mean_rank']:.2f}" if math.isfinite(r["mean_rank"]) else "-"
        why = "not ranked: too few runs" if r["n"] else "not run: skipped everywhere"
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
        [a, _ci(*board.rows[a][m]), f"{board.rows[a]['k']}/{board.rows[a]['n']}",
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


def _trials(status: dict[str, int]) -> str:
    done = f"{status.get('done', 0)} done"
    return done + "".join(f", {status[k]} {k}" for k in ("skipped", "failed") if status.get(k))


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


# -- figures -------------------------------------------------------------------------------------
def _no_bar(board: Board, algo: str, geometry: bool) -> str:
    """Why a learner has no bar in a panel of ``iqm.png``."""
    if not geometry:  # a quality panel: no done run on the worlds of that quality
        return "not run on these worlds"
    return "not ranked (too few runs)" if board.rows[algo]["n"] else "not run (skipped everywhere)"


def _iqm_figure(folder: Path, board: Board) -> Path:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    ms, kinds = board.measures, _kinds(board)
    order = sorted(board.learners, key=lambda a: -_finite(board.rows[a][ms[0]][0]))
    names = [*order, *(r for r in (RANDOM, ORACLE, BAND) if r in board.rows)]
    panels = [(m, f"geometry at competence\n({m})") for m in ms]
    panels += [(f"quality_{k}", f"quality: {QUALITY_NAMES.get(k, k)}") for k in kinds]
    fig = Figure(figsize=(3.2 * len(panels) + 1.5, 0.42 * len(names) + 2.0), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(1, len(panels), sharey=True))
    for ax, (key, title) in zip(axes, panels, strict=True):
        values = [board.rows[a][key] for a in names]
        ends = [v for t in values for v in t if math.isfinite(v)]
        lo_x, hi_x = min([0.0, *ends]), max([1.0, *ends])
        pad = 0.06 * (hi_x - lo_x)
        ax.set_xlim(lo_x - pad, hi_x + pad)  # every bar inside the axes
        if key in ms and BAND in board.rows:
            _, blo, bhi = board.rows[BAND][key]
            if math.isfinite(blo):
                ax.axvspan(blo, bhi, color="0.5", alpha=0.18, lw=0)
        for y, (a, (p, lo, hi)) in enumerate(zip(names, values, strict=True)):
            if not math.isfinite(p):
                why = _no_bar(board, a, key in ms)
                ax.text(lo_x, y, f" {why}", va="center", fontsize="x-small")
                continue
            color = "0.55" if a in REFERENCES else "tab:blue"
            ax.barh(y, max(hi - lo, 1e-3), left=lo, height=0.6, color=color, alpha=0.55)
            ax.plot([p, p], [y - 0.3, y + 0.3], color="k")
        ax.set_yticks(range(len(names)), [_short(a, board) for a in names])
        ax.set_title(title, fontsize="small")
    axes[0].invert_yaxis()
    fig.suptitle(
        f"{board.suite.tag}: IQM over competent runs (95 % CI); grey span: optimal-policy band "
        "(5-95 %)",
        fontsize="medium",
    )
    fig.tight_layout()
    return save_figure(fig, folder / "iqm.png", palette=True)


def _short(a: str, board: Board) -> str:
    if a == BAND:
        return "optimal (band)"
    if a in REFERENCES:
        return a
    return a if board.rows[a]["ranked"] else f"{a} (not ranked)"


def _profiles_figure(folder: Path, board: Board) -> Path:
    from matplotlib.figure import Figure

    from smembed.benchmarks.suite.stats import performance_profile
    from smembed.embedding.figures import DPI, save_figure

    m = board.measures[0]
    fig = Figure(figsize=(6.5, 4.2), dpi=DPI)
    ax = fig.subplots()
    for a in board.learners:
        ranked = board.ranked(a)
        if not ranked:
            continue
        prof, lo, hi = performance_profile(board.tasks(a, m, ranked), TAUS, reps=300)
        (line,) = ax.plot(TAUS, prof, label=a)
        ax.fill_between(TAUS, lo, hi, color=line.get_color(), alpha=0.15)
    band = [np.concatenate([np.array(v) for v in board.band[e][m].values()]) for e in board.band]
    if band:
        prof, lo, hi = performance_profile(band, TAUS, reps=300)
        ax.plot(TAUS, prof, color="0.4", ls="--", label="optimal-policy band")
        ax.fill_between(TAUS, lo, hi, color="0.5", alpha=0.15)
    ax.set_xlabel(rf"geometry at competence $\tau$ ({m}; 0 random walk, 1 perfect)")
    ax.set_ylabel(r"fraction of competent runs with score $> \tau$")
    ax.set_title(f"{board.suite.tag}: performance profiles (ranked cells)", fontsize="medium")
    ax.legend(fontsize="small")
    fig.tight_layout()
    return save_figure(fig, folder / "profiles.png", palette=True)


def _heatmap_figure(folder: Path, board: Board) -> Path:
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch, Rectangle

    from smembed.embedding.figures import DPI, save_figure

    m, exps = board.measures[0], board.experiments
    names = [*board.learners, *([BAND] if board.band else [])]
    grid = np.full((len(names), len(exps)), np.nan)
    text = [["" for _ in exps] for _ in names]
    for i, a in enumerate(names):
        for j, e in enumerate(exps):
            if a == BAND:
                v = [x for d in board.band.get(e, {}).get(m, {}).values() for x in d]
                if v:
                    grid[i, j] = float(np.median(v))
                    text[i][j] = f"{grid[i, j]:.2f}\nmedian"
                continue
            c = board.cell(a, e)
            if c.ranked:
                grid[i, j] = _iqm(c.scores[m])
                text[i][j] = f"{grid[i, j]:.2f}\n{c.rate()}"
            elif (a, e) in board.skipped and not c.n:
                text[i][j] = "skipped"
            elif c.n:
                text[i][j] = f"too few\n{c.rate()}"
            else:
                text[i][j] = "not run"
    fig = Figure(figsize=(1.15 * len(exps) + 3.5, 0.55 * len(names) + 2.2), dpi=DPI)
    ax = fig.subplots()
    im = ax.imshow(np.ma.masked_invalid(grid), cmap="viridis", vmin=0, vmax=1, aspect="auto")
    for i in range(len(names)):
        for j in range(len(exps)):
            v = grid[i, j]
            if not math.isfinite(v):  # not ranked or skipped: grey, hatched, labelled
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor="0.85",
                                       hatch="//", edgecolor="0.6", lw=0))  # fmt: skip
            ax.text(j, i, text[i][j], ha="center", va="center", fontsize="x-small",
                    color="k" if not math.isfinite(v) or v >= 0.5 else "w")  # fmt: skip
    ax.set_xticks(range(len(exps)), exps, rotation=35, ha="right")
    ax.set_yticks(range(len(names)), [_short(a, board) if a == BAND else a for a in names])
    fig.colorbar(im, ax=ax, label=f"IQM geometry at competence ({m})")
    grey = Patch(facecolor="0.85", hatch="//", edgecolor="0.6",
                 label=f"no score: skipped, or fewer than {MIN_RUNS} competent runs")  # fmt: skip
    ax.legend(handles=[grey], loc="upper center", bbox_to_anchor=(0.5, -0.35), fontsize="x-small",
              frameon=False)  # fmt: skip
    ax.set_title(f"{board.suite.tag}: geometry at competence per cell", fontsize="medium")
    fig.tight_layout()
    return save_figure(fig, folder / "heatmap.png", palette=True)


def _steps_figure(folder: Path, board: Board) -> Path:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    m, exps = board.measures[0], board.experiments
    cols = min(4, len(exps))
    rows = math.ceil(len(exps) / cols)
    fig = Figure(figsize=(max(3.3 * cols, 6.5), 2.9 * rows + 1.0), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    colors = {a: f"C{i % 10}" for i, a in enumerate(board.learners)}
    for ax, e in zip(axes, exps, strict=False):
        band = [x for d in board.band.get(e, {}).get(m, {}).values() for x in d]
        if band:
            lo, hi = np.percentile(band, [5, 95])
            ax.axhspan(lo, hi, color="0.5", alpha=0.2, lw=0)
        for a in board.learners:
            c = board.cell(a, e)
            if c.steps:
                ax.scatter(c.steps, c.scores[m], s=16, color=colors[a],
                           marker="o" if c.ranked else "x", label=a)  # fmt: skip
        ax.set_title(e, fontsize="small")
        ax.set_xlabel("steps to competence", fontsize="x-small")
        ax.tick_params(labelsize="x-small")
    for ax in axes[len(exps) :]:
        ax.set_axis_off()
    axes[0].set_ylabel(f"geometry at competence ({m})", fontsize="x-small")
    handles: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    found = [(handles[a], a) for a in board.learners if a in handles]
    if found:
        fig.legend([h for h, _ in found], [a for _, a in found], loc="lower center",
                   ncols=len(found), fontsize="small", frameon=False)  # fmt: skip
    fig.suptitle(
        f"{board.suite.tag}: sample efficiency vs geometry at competence\n(x: fewer than "
        f"{MIN_RUNS} competent runs; grey: the optimal-policy band's draws, 5-95 %)",
        fontsize="small",
    )
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    return save_figure(fig, folder / "steps.png", palette=True)


# -- the verdict ---------------------------------------------------------------------------------
def verdict(board: Board) -> list[str]:
    """Return the verdict's sentences, by :data:`CRITERION` (with intervals)."""
    m = board.measures[0]
    ranked = [a for a in board.learners if board.rows[a]["ranked"]]
    if not ranked:
        return [
            f"No learner has {MIN_RUNS} competent runs on any experiment: there is no verdict "
            "(too few runs); the competence-rate table shows how far each got."
        ]
    best = max(ranked, key=lambda a: _finite(board.rows[a][m][0]))
    lines = [
        f"Highest IQM geometry at competence: {best}, {_ci(*board.rows[best][m])} "
        f"({m}; over {board.rows[best]['ranked']} experiment(s) where it has {MIN_RUNS}+ "
        "competent runs)."
    ]
    more = [p for p in board.pairs if p["verdict"] in ("X knows more", "Y knows more")]
    within = [p for p in board.pairs if p["verdict"] == "within the optimal-policy spread"]
    for p in more:
        x, y = (p["x"], p["y"]) if p["verdict"] == "X knows more" else (p["y"], p["x"])
        lines.append(
            f"{x} knows more geometry than {y}: P({p['x']} > {p['y']}) = "
            f"{_ci(p['p_x_better'], p['low'], p['high'])}, IQM difference "
            f"{abs(p['iqm_difference']):.3f} >= band width {p['band_width']:.3f} "
            f"({p['experiments']} shared experiment(s))."
        )
    if within:
        pairs = ", ".join(f"{p['x']}-{p['y']}" for p in within)
        lines.append(f"Within the optimal-policy spread (difference < band width): {pairs}.")
    if not more:
        lines.append("No pair of learners is told apart beyond that spread by the criterion.")
    return lines


def _world_lines(board: Board) -> list[list[Any]]:
    out = []
    for w in board.worlds:
        e = w["experiment"]
        if not w["ranked"]:
            out.append([e, "-", "too few runs for every learner", "-", "-"])
            continue
        best = w["best"]
        told = [c["y"] for c in w["against"] if c["verdict"] == "X knows more"]
        spread = [c["y"] for c in w["against"] if c["verdict"].startswith("within")]
        apart = [c["y"] for c in w["against"] if c["verdict"] == "not told apart"]
        parts = []
        if told:
            parts.append(f"more than {', '.join(told)}")
        if spread:
            parts.append(f"within the spread of {', '.join(spread)}")
        if apart:
            parts.append(f"not told apart from {', '.join(apart)}")
        rho = w["spearman"]
        steps = (
            f"fastest {w['fastest']} ({w['median_steps'][w['fastest']]:,.0f} steps); "
            f"Spearman(steps, geometry) = {rho:.2f} over {w['n_runs']} runs"
            if math.isfinite(rho)
            else f"fastest {w['fastest']}"
        )
        slow = "yes" if w["slow_knows_more"] else "no"
        out.append(
            [e, f"{best} {w['iqm'][best]:.3f}", "; ".join(parts) or "the only ranked learner",
             steps, slow]
        )  # fmt: skip
    return out


def summary(folder: Path, board: Board, info: dict[str, Any], trials: dict[str, Any]) -> Path:
    """Write ``summary.md``: verdict, leaderboard, comparisons, competence, steps, figures."""
    from smembed.benchmarks.common.tables import markdown_table
    from smembed.benchmarks.suite.report import provenance

    seeds = sorted({int(t["seed"]) for t in trials.values()})
    poi = [
        [p["x"], p["y"], _ci(p["p_x_better"], p["low"], p["high"]),
         f"{p['iqm_difference']:+.3f}", f"{p['band_width']:.3f}", p["verdict"], p["experiments"]]
        for p in board.pairs
    ]  # fmt: skip
    lines = [
        f"### The geometry suite ({board.suite.tag}): at matched competence, whose policies know "
        "more geometry?",
        "",
        "*Claim (beyond the paper):* a policy that knows more geometry embeds its world closer to "
        "the truth. Each run's geometry is read at its first checkpoint of competence, on the "
        "scale 1 - E / E_random (0 = random walk on the same starts, 1 = perfect recovery), "
        f"primary measure `{board.measures[0]}`.",
        "",
        "**Here:** " + " ".join(verdict(board)),
        "",
        f"*Criterion:* {CRITERION}",
        "",
        leaderboard(board),
        "",
        "**Pairs** (shared experiments where both are ranked):",
        "",
        markdown_table(["X", "Y", "P(X > Y) [95% CI]", "IQM X - Y", "band width", "verdict",
                        "experiments"], poi) if poi else "(no two learners ranked on a shared "
        "experiment)",
        "",
        "**Per world** (geometry at competence; the best ranked learner against the others):",
        "",
        markdown_table(["experiment", "most geometry (IQM)", "against the others",
                        "steps to competence", "slow and knows more"], _world_lines(board)),
        "",
        f"**Competence rate** (competent runs of done runs; ranked from {MIN_RUNS}):",
        "",
        competence_rates(board),
        "",
    ]  # fmt: skip
    for fig in ("iqm.png", "heatmap.png", "steps.png", "profiles.png"):
        lines += [f"![{fig[:-4]}]({fig})", ""]  # relative to this file's own folder
    finished = sum(1 for t in trials.values() if t["status"] != "failed")
    planned = int(info.get("planned") or 0)
    if planned > finished:
        lines.append(
            f"- **Partial run: {finished} of {planned} planned trials finished**; `--resume` "
            "with the same command finishes the others."
        )
    lines += [
        "- IQM: interquartile mean over experiments x competent runs; 95 % stratified bootstrap "
        "intervals (experiments are the strata). Quality is aggregated per kind (each "
        "experiment's `quality`: SPL, success rate, or the normalised score (score - random) / "
        "(oracle - random)), never across kinds.",
        f"- The optimal-policy band: {board.suite.band} optimal policies per experiment and seed "
        "with random tie-breaks (GridWorld: a random shortest move per cell; RovingEye: the "
        "oracle aiming at a point drawn within half the goal radius of the goal; a PointMaze: "
        "the waypoint oracle with random shortest-path tie-breaks and aim points), on the same "
        "starts. The references are labelled by what is true by construction and are never ranked.",
        "- Learners ranked on different experiments (LSPI runs the grids only; DQN and QR-DQN "
        "no continuous moves; SAC and TD3 continuous ones only) are averaged over different "
        "worlds in the leaderboard: compare them through the pairs table, which uses the "
        "experiments both are ranked on.",
        "- Per-experiment tables: `experiments.md`; per-run scores: `scores.csv`; competence "
        "rates: `competence.csv`; pairs: `improvement.csv`.",
        *provenance(info, seeds, model=True),
        "",
    ]
    path = folder / "summary.md"
    path.write_text("\n".join(lines))
    return path


# -- the worked example (docs/suite.md) ----------------------------------------------------------
def example(board: Board, results: list[dict[str, Any]], where: str) -> str:
    """Return a worked example from this run: one competent run read the way the report reads it.

    The run: on the first experiment with a ranked learner, the best learner's competent run
    with the median geometry at competence; where none is ranked, the learner with the most
    competent runs on the first experiment that has one (its cell is then not ranked).
    """
    from smembed.benchmarks.common.tables import markdown_table
    from smembed.benchmarks.suite.scores import _float, _quality

    m = board.measures[0]
    world = next((w for w in board.worlds if w["ranked"]), None)
    if world is not None:
        e, a = world["experiment"], world["best"]
    else:
        cells = [(c.k, e, a) for e in board.experiments for a in board.learners
                 for c in [board.cell(a, e)] if c.k]  # fmt: skip
        if not cells:
            return f"(No run of `{where}` became competent: no worked example.)"
        _, e, a = max(cells, key=lambda t: (t[0], -board.experiments.index(t[1])))
    exp = board.suite.experiments[e]
    runs = sorted(
        (s for s in board.scores if s["algo"] == a and s["experiment"] == e and s["competent"]),
        key=lambda s: s["geometry_score"],
    )
    run = runs[(len(runs) - 1) // 2]
    trial = f"{e}|{a}|{run['seed']}"
    rows = sorted((r for r in results if r["trial"] == trial), key=lambda r: int(r["checkpoint"]))
    ref = {"random_score": math.nan, "oracle_score": math.nan}
    for r in results:
        if r["experiment"] == e and r["seed"] == str(run["seed"]) and r["algo"] in (RANDOM, ORACLE):
            ref[f"{r['algo']}_score"] = _float(r.get("mean_score"))
    e_random = run[f"random_{m}"]
    body = []
    for i, r in enumerate(rows):
        q, err = _quality(r, exp.quality, ref), _float(r.get(m))
        mark = " **<- competent**" if i == run["competence_checkpoint"] else ""
        body.append([r["checkpoint"], r["timesteps"], f"{q:.3f}{mark}", f"{err:.3f}",
                     f"{1 - err / e_random:.3f}"])  # fmt: skip
    cell = board.cell(a, e)
    band = [x for d in board.band.get(e, {}).get(m, {}).values() for x in d]
    lo, med, hi = np.percentile(band, [5, 50, 95]) if band else (math.nan,) * 3
    width = board.band_width(m, [e])
    lines = [
        f"From `{where}`: {a} on `{e}`, seed {run['seed']} (its median competent run there). "
        f"Competence is {exp.quality} >= {exp.competence:g}. The random walk's `{m}` on the same "
        f"starts is E_random = {e_random:.3f}, so each checkpoint's score is "
        f"1 - E / {e_random:.3f}:",
        "",
        markdown_table(["checkpoint", "timesteps", exp.quality, m, "1 - E / E_random"], body),
        "",
        f"The run is competent from checkpoint {run['competence_checkpoint']} "
        f"({run['steps_to_competence']:,.0f} steps: its steps to competence"
        + (
            "; its timesteps count policy iterations, and it collected its whole budget of "
            "samples before the first"
            if str(rows[int(run["competence_checkpoint"])]["timesteps"])
            != f"{run['steps_to_competence']:.0f}"
            else ""
        )
        + "), where its geometry "
        f"at competence is {run['geometry_score']:.3f}; at the final checkpoint it is "
        f"{run['final_geometry_score']:.3f}. Over its {cell.k} competent runs of {cell.n} "
        f"(`competent {cell.rate()}`), the cell's IQM is {_iqm(cell.scores[m]):.3f}"
        + ("" if cell.ranked else f" (not ranked: fewer than {MIN_RUNS} competent runs)")
        + ". The "
        f"optimal policies with random tie-breaks on this experiment score {med:.3f} "
        f"(5-95 % of the draws: {lo:.3f}-{hi:.3f}); the IQM over its seeds of one draw per seed "
        f"varies over a 5-95 % width of {width:.3f}: a difference between two learners' IQMs "
        "here smaller than that is within the optimal-policy spread.",
    ]
    return "\n".join(lines)


def write_competence_report(
    folder: Path,
    suite: Suite,
    results: list[dict[str, Any]],
    trials: dict[str, Any],
    info: dict[str, Any],
    reps: int = 2000,
) -> list[Path]:
    """Write the v1 report files into ``folder`` (module docstring); return their paths."""
    from smembed.benchmarks.suite.definition import SuiteError
    from smembed.benchmarks.suite.scores import competence_table

    scores = competence_table(results, trials, suite)
    if not scores:
        raise SuiteError(f"folder {folder} has no finished trial to report.")
    board = build(scores, trials, suite, reps)
    aggregate(board)
    paths = _write_csvs(folder, board)
    for name, text in (
        ("leaderboard.md", leaderboard(board)),
        ("leaderboard-readme.md", compact(board)),
        ("experiments.md", competence_rates(board) + "\n\n" + experiment_tables(board)),
        ("example.md", example(board, results, folder.as_posix())),
    ):
        (folder / name).write_text(text + "\n")
        paths.append(folder / name)
    paths += [f(folder, board) for f in (_iqm_figure, _profiles_figure, _heatmap_figure,
                                         _steps_figure)]  # fmt: skip
    paths.append(summary(folder, board, info, trials))
    return paths
