"""The numbers of the competence-format report: cells, the board, aggregates, pairs, worlds.

:func:`build` groups the per-run scores (:func:`scores.competence_table`) into a :class:`Board`
of (learner, experiment) :class:`Cell` objects, the optimal-policy band and the references;
:func:`aggregate` fills its per-learner rows, its pairs and its per-world comparisons, judged by
:data:`CRITERION` (:func:`_judge`). The tables, figures and summary only read the board.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import BAND, ORACLE, RANDOM, REFERENCES, Suite
from smembed.benchmarks.suite.formatting import first_errors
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
    failed: dict[str, str] = field(default_factory=dict)
    """Algorithm -> the error of its first failed trial (learners with a failed trial)."""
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


def domain(experiment: str) -> str:
    """Return an experiment's domain: its id before the first ``/`` (``grid/open`` -> ``grid``)."""
    return experiment.split("/")[0]


def domains(experiments: Sequence[str]) -> dict[str, list[str]]:
    """Group experiment ids by domain, in first-seen order."""
    out: dict[str, list[str]] = {}
    for e in experiments:
        out.setdefault(domain(e), []).append(e)
    return out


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
    return Board(suite, scores, experiments, learners, cells, band, refs, skipped, reps, status,
                 first_errors(trials))  # fmt: skip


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
