"""The levels report's judgments: null models, scopes, the headline and the re-read.

What the report of a levels-format folder (geometry-v3) concludes from the boards of
:func:`~smembed.benchmarks.suite.leaderboard.levels.build_levels`:

- **null models** and the flag of :data:`CREDIT` (:func:`cannot_credit`; :func:`credited`: the
  boards without the flagged experiments, which the leaderboard's IQMs are over): policies that know
  nothing about the task, measured on the same starts: each learner's untrained policy (its
  snapshot 0, ``start_score_<m>`` of the reads) and a pose echo (reads of algo :data:`ECHO`,
  when the folder has them). On an experiment where one of them embeds the world as well as the
  oracle, the measure cannot credit knowledge, and no verdict is drawn there;
- **scopes** (:func:`judge_scopes`): the pairs judged by :data:`reading.RULE` over every
  experiment that is not flagged, and over each domain's (a domain is an experiment id's prefix
  before ``/``: ``grid``, ``eye``, ``maze``), on all snapshots and on every other one;
- the **headline** (:func:`headline`): drawn from the pairs only, so a learner ranked on fewer
  experiments is never put above one ranked on more by an IQM over other worlds;
- **saturated** domains (:data:`SATURATED`): where the measurement cannot separate learners.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import BAND, ECHO, ORACLE
from smembed.benchmarks.suite.formatting import _ci
from smembed.benchmarks.suite.leaderboard.landing import slope_interval
from smembed.benchmarks.suite.leaderboard.levels import LevelBoards, judge
from smembed.benchmarks.suite.leaderboard.metrics import Board, _iqm, domains
from smembed.benchmarks.suite.reading import FLIP, SPACING, check_landing, check_spacing

#: Reference algorithms that are null models (besides each learner's untrained policy).
NULLS = (ECHO,)
#: Declared before any geometry-v3 result was seen (issue 33, item 2).
CREDIT = (
    "Declared before any geometry-v3 result was seen: an experiment cannot credit knowledge "
    "when a null model (a policy that knows nothing about the task: a learner's untrained "
    "policy, or the pose echo) has an IQM geometry over its seeds at or above the oracle's, or "
    "inside the optimal-policy band (at or above the 5 % end of the band's draws there). On "
    "such an experiment a good geometry does not show that a policy knows the world, so no "
    "verdict of knowing more geometry is drawn there: its numbers are shown, its pairs are not "
    "judged, and it is left out of the experiments the verdicts are drawn from."
)
#: Declared before any geometry-v3 result was seen.
SATURATED = (
    "Declared before any geometry-v3 result was seen: a domain cannot separate learners at a "
    "level when the margin there is set by its floor (the optimal-policy band and the oracle "
    "on fresh starts vary by less) and the oracle's geometry and every ranked learner's IQM "
    "there lie within twice the floor of 1 (perfect recovery): every competent policy recovers "
    "the geometry almost exactly, so what is left between learners is below what the scale "
    "resolves; its verdicts are replaced by 'cannot separate learners at <level>'."
)
NOT_JUDGED = "not judged: a null model embeds it as well as the oracle"
KNOWS = ("X knows more", "Y knows more")
ALL = "all"


# -- null models ---------------------------------------------------------------------------------
def cannot_credit(
    nulls: Mapping[str, Sequence[float]], oracle: Sequence[float], band: Sequence[float] = ()
) -> dict[str, Any] | None:
    """Return the strongest null model that embeds an experiment as well as the oracle, or None.

    Parameters
    ----------
    nulls : mapping of str to sequence of float
        Null model name -> its geometry ``1 - E / E_random`` on each seed (non-finite dropped).
    oracle : sequence of float
        The oracle's geometry on each seed.
    band : sequence of float, optional
        The optimal-policy band's draws on the experiment (empty: no band).

    Returns
    -------
    dict or None
        ``null``, ``geometry`` (its IQM), ``oracle`` (the oracle's IQM), ``band_low`` (the 5 %
        end of the band's draws; NaN without a band) and ``threshold`` (the lower of the two),
        when the strongest null's IQM is at or above the threshold (:data:`CREDIT`).
    """
    o = _iqm(list(oracle))
    draws = np.asarray([x for x in band if math.isfinite(x)], dtype=float)
    low = float(np.percentile(draws, 5)) if draws.size else math.nan
    ends = [v for v in (o, low) if math.isfinite(v)]
    iqms = {name: _iqm(list(v)) for name, v in nulls.items()}
    iqms = {k: v for k, v in iqms.items() if math.isfinite(v)}
    if not ends or not iqms:
        return None
    strongest = max(iqms, key=lambda k: iqms[k])
    threshold = min(ends)
    if iqms[strongest] < threshold:
        return None
    return {"null": strongest, "geometry": iqms[strongest], "oracle": o, "band_low": low,
            "threshold": threshold}  # fmt: skip


def null_scores(
    reads: Sequence[dict[str, Any]], experiment: str, measure: str, learners: Sequence[str]
) -> dict[str, list[float]]:
    """Return each null model's geometry per seed on ``experiment`` (:func:`cannot_credit`).

    A learner's untrained policy is named ``untrained <learner>``; the echo by its algo.
    """
    out: dict[str, list[float]] = {}
    for s in reads:
        if s["experiment"] != experiment:
            continue
        if s["algo"] in learners:
            out.setdefault(f"untrained {s['algo']}", []).append(s[f"start_score_{measure}"])
        elif s["algo"] in NULLS:
            out.setdefault(s["algo"], []).append(s[f"final_score_{measure}"])
    return out


def reference_scores(
    reads: Sequence[dict[str, Any]], experiment: str, algo: str, measure: str
) -> list[float]:
    """Return a reference's geometry per run on ``experiment``.

    The oracle on the trials' own starts (not its fresh draws), each band draw, each null's run.
    """
    return [
        s[f"final_score_{measure}"]
        for s in reads
        if s["experiment"] == experiment
        and s["algo"] == algo
        and (algo != ORACLE or s.get("draw", "") == "")
    ]


def credit_flags(lb: LevelBoards) -> dict[str, dict[str, Any]]:
    """Return the experiments that cannot credit knowledge (:data:`CREDIT`), with why."""
    m, out = lb.measure, {}
    for e in lb.board.experiments:
        flag = cannot_credit(
            null_scores(lb.reads, e, m, lb.board.learners),
            reference_scores(lb.reads, e, ORACLE, m),
            reference_scores(lb.reads, e, BAND, m),
        )
        if flag is not None:
            out[e] = flag
    return out


def credited(lb: LevelBoards, flags: Mapping[str, Any]) -> LevelBoards:
    """Return ``lb`` on the experiments that can credit knowledge only (the leaderboard's IQMs).

    An experiment where a null model embeds the world as well as the oracle (:data:`CREDIT`)
    gives no verdict, so it is no part of an IQM a row is ordered by either: its numbers stay in
    ``experiments.md`` and the figures. The boards are re-aggregated over the others (a
    bootstrap per learner and level: compute it once per report); the view has no ``half``
    boards (the leaderboard reads all snapshots only); ``lb`` itself is left as it was.
    """
    if not flags:
        return lb
    from smembed.benchmarks.suite.leaderboard.metrics import aggregate

    boards = {}
    for level, b in lb.boards.items():
        keep = [e for e in b.experiments if e not in flags]
        boards[level] = replace(b, experiments=keep, rows={}, pairs=[], worlds=[])
        aggregate(boards[level])
    return replace(lb, boards=boards, half={})


def uncredited(lb: LevelBoards, flags: Mapping[str, Any]) -> list[str]:
    """Learners with done runs only on experiments that cannot credit knowledge."""
    board = lb.board
    ran = {a: [e for e in board.experiments if board.cell(a, e).n] for a in board.learners}
    return [a for a, exps in ran.items() if exps and all(e in flags for e in exps)]


def flag_text(e: str, flag: dict[str, Any]) -> str:
    """One sentence: why ``e`` cannot credit knowledge."""
    band = f", the band's 5 % end {flag['band_low']:.3f}" if math.isfinite(flag["band_low"]) else ""
    return (
        f"{e} cannot credit knowledge: {flag['null']} has geometry {flag['geometry']:.3f} "
        f"(IQM over seeds) against the oracle's {flag['oracle']:.3f}{band}"
    )


# -- scopes --------------------------------------------------------------------------------------
@dataclass
class Scope:
    """Pairs judged over one set of experiments: every one not flagged, or one domain's."""

    name: str
    experiments: list[str]
    """The experiments judged (none flagged)."""
    flagged: list[str] = field(default_factory=list)
    """The scope's experiments that cannot credit knowledge (left out)."""
    pairs: list[dict[str, Any]] = field(default_factory=list)
    half_pairs: list[dict[str, Any]] = field(default_factory=list)
    saturated: dict[str, str] = field(default_factory=dict)
    """Level -> why the scope cannot separate learners there (:data:`SATURATED`)."""


def restricted(boards: Mapping[str, Board], experiments: Sequence[str]) -> dict[str, Board]:
    """Return the boards with only ``experiments`` (cells, rows and references as they are)."""
    keep = set(experiments)
    return {k: replace(b, experiments=[e for e in b.experiments if e in keep])
            for k, b in boards.items()}  # fmt: skip


def judge_scopes(lb: LevelBoards, flags: Mapping[str, Any]) -> list[Scope]:
    """Judge the pairs over every unflagged experiment (``all``) and over each domain's.

    A domain whose experiments are all flagged is judged on them for the numbers, and each of
    its pairs' verdicts is :data:`NOT_JUDGED`.
    """
    exps = lb.board.experiments
    groups = {ALL: exps, **domains(exps)}
    out = []
    for name, members in groups.items():
        flagged = [e for e in members if e in flags]
        judged = [e for e in members if e not in flags]
        scope = Scope(name, judged, flagged)
        on = judged or (flagged if name != ALL else [])
        if on:
            scope.pairs = judge(lb, restricted(lb.boards, on))
            scope.half_pairs = judge(lb, restricted(lb.half, on))
        if not judged:
            for p in [*scope.pairs, *scope.half_pairs]:
                p["verdict"] = NOT_JUDGED
        scope.saturated = saturated(lb, judged) if judged else {}
        if scope.saturated.get(lb.primary):
            for p in [*scope.pairs, *scope.half_pairs]:
                p["verdict"] = f"cannot separate learners at {lb.primary}"
        if lb.suite.reading is not None and lb.suite.reading.spacing_check:
            check_spacing(scope.pairs, scope.half_pairs)
        if lb.suite.reading is not None and lb.suite.reading.landing_check:
            check_landing(scope.pairs, slope_interval(lb.landing, lb.primary, name))
        out.append(scope)
    return out


def saturated(lb: LevelBoards, experiments: Sequence[str]) -> dict[str, str]:
    """Return the levels at which ``experiments`` cannot separate learners (:data:`SATURATED`)."""
    mg, by = lb.margin(list(experiments))
    if by != "floor":
        return {}
    m, out = lb.measure, {}
    oracle = _iqm([x for e in experiments for x in reference_scores(lb.reads, e, ORACLE, m)])
    for level in lb.levels:
        board = lb.boards[level]
        iqms = [scope_iqm(board, a, experiments)[0] for a in board.learners]
        iqms = [v for v in iqms if math.isfinite(v)]
        top = 1.0 - 2.0 * mg
        if iqms and math.isfinite(oracle) and oracle >= top and min(iqms) >= top:
            out[level] = (
                f"margin = floor {mg:.3f}; oracle {oracle:.3f}, ranked learners "
                f"{min(iqms):.3f}-{max(iqms):.3f}, all within {2 * mg:.3f} of 1"
            )
    return out


def scope_iqm(board: Board, algo: str, experiments: Sequence[str]) -> tuple[float, float, float]:
    """IQM (95 % interval) of ``algo``'s reads on the ranked cells among ``experiments``."""
    from smembed.benchmarks.suite.stats import iqm_interval

    ranked = [e for e in experiments if board.cell(algo, e).ranked]
    return iqm_interval(board.tasks(algo, board.measures[0], ranked), reps=board.reps)


# -- reading the pairs ---------------------------------------------------------------------------
def winner(p: dict[str, Any]) -> tuple[str, str] | None:
    """Return (who knows more, than whom) of a pair, or None."""
    if p["verdict"] == "X knows more":
        return p["x"], p["y"]
    if p["verdict"] == "Y knows more":
        return p["y"], p["x"]
    return None


def pair_sentence(p: dict[str, Any]) -> str:
    """``X knows more geometry than Y: P(X > Y) = ..., IQM difference ... (margin ..., ...)``."""
    won = winner(p)
    assert won is not None
    q = oriented(p, won[0])
    return (
        f"{q['x']} knows more geometry than {q['y']}: P({q['x']} > {q['y']}) = "
        f"{_ci(q['p_x_better'], q['low'], q['high'])}, IQM difference "
        f"{_ci(q['iqm_difference'], q['difference_low'], q['difference_high'])} above the "
        f"margin {q['margin']:.3f} ({q['margin_by']}; {q['experiments']} shared experiment(s))"
    )


def headline(scope: Scope, level: str) -> str:
    """Return the summary's first sentence, drawn from the pairs on shared experiments only.

    Learners are named by how many others they know more geometry than (each pair on the
    experiments both are ranked on), never by an IQM over different experiments.
    """
    won: dict[str, list[str]] = {}
    lost: dict[str, list[str]] = {}
    for p in scope.pairs:
        w = winner(p)
        if w is not None:
            won.setdefault(w[0], []).append(w[1])
            lost.setdefault(w[1], []).append(w[0])
    if not scope.pairs:
        return (
            f"no two learners are ranked at {level} on a shared experiment that can credit "
            "knowledge: there is no verdict"
        )
    if not won:
        return (
            f"at {level}, no learner knows more geometry than another by the rule "
            f"({len(scope.pairs)} pair(s) on shared experiments)"
        )
    shared = {a: max(p["experiments"] for p in scope.pairs if a in (p["x"], p["y"])) for a in won}
    order = sorted(won, key=lambda a: (-len(won[a]), len(lost.get(a, [])), -shared[a], a))
    parts = []
    for a in order:
        below = f" (and less than {', '.join(lost[a])})" if lost.get(a) else ""
        parts.append(f"{a} knows more geometry than {', '.join(won[a])}{below}")
    return f"at {level}, on the experiments each pair shares: " + "; ".join(parts)


def oriented(p: dict[str, Any], x: str) -> dict[str, Any]:
    """Return pair ``p`` with ``x`` as its X (verdicts and differences turned when needed)."""
    if p["x"] == x:
        return p
    q = dict(p, x=p["y"], y=p["x"], verdict=FLIP.get(p["verdict"], p["verdict"]),
             primary_verdict=FLIP.get(p["primary_verdict"], p["primary_verdict"]))  # fmt: skip
    for key in [k for k in p if k.startswith("difference") or k == "iqm_difference"]:
        q[key] = -p[key] if isinstance(p[key], float) else p[key]
    q["difference_low"], q["difference_high"] = -p["difference_high"], -p["difference_low"]
    q["p_x_better"], q["low"], q["high"] = 1 - p["p_x_better"], 1 - p["high"], 1 - p["low"]
    return q


def reread(scope: Scope) -> list[dict[str, Any]]:
    """Each pair's verdict on all snapshots and on every other one (``reread.csv``).

    ``verdict``: as printed; ``verdict_all``: the rule's on all snapshots (before the spacing
    check of :data:`reading.SPACING_RULE`, where the suite has one); ``changed``: the two reads'
    verdicts differ; ``reversed``: a verdict of knowing more on one read is not the same
    verdict on the other (it vanished, appeared or turned); ``turned``: it is contradicted
    there (the other learner knows more, or the two are within the spread); ``withheld``: the
    spacing check printed the pair as depending on the snapshot spacing.
    """
    half = {frozenset((p["x"], p["y"])): p for p in scope.half_pairs}
    out = []
    for p in scope.pairs:
        h = half.get(frozenset((p["x"], p["y"])))
        h = oriented(h, p["x"]) if h is not None else None
        v_half = h["verdict"] if h is not None else "not ranked on every other snapshot"
        v_all = p.get("verdict_all", p["verdict"])
        knows = v_all in KNOWS or v_half in KNOWS
        out.append(
            {"scope": scope.name, "x": p["x"], "y": p["y"], "verdict": p["verdict"],
             "verdict_all": v_all, "verdict_half": v_half, "iqm_difference": p["iqm_difference"],
             "iqm_difference_half": h["iqm_difference"] if h is not None else math.nan,
             "changed": v_all != v_half, "reversed": knows and v_all != v_half,
             "turned": _contradicts(v_all, v_half) or _contradicts(v_half, v_all),
             "withheld": p["verdict"] == SPACING}
        )  # fmt: skip
    return out


def _contradicts(a: str, b: str) -> bool:
    """Whether verdict ``a`` of knowing more is contradicted by ``b`` (the other way, or a tie)."""
    return a in KNOWS and ((b in KNOWS and b != a) or b == "within the spread")


def pair_rows(scopes: Sequence[Scope], near: Sequence[str]) -> list[dict[str, Any]]:
    """Rows of ``pairs.csv``: every scope's primary-level pairs (:data:`reading.RULE`)."""
    out = []
    for s in scopes:
        for p in s.pairs:
            row = {"scope": s.name, "experiments_judged": " ".join(s.experiments) or
                   " ".join(s.flagged)}  # fmt: skip
            row.update({k: p[k] for k in ("x", "y", "p_x_better", "low", "high", "iqm_difference",
                                          "difference_low", "difference_high", "margin",
                                          "margin_by", "primary_verdict", "verdict",
                                          "experiments")})  # fmt: skip
            for level in near:
                row[f"difference_{level}"] = p.get(f"difference_{level}", math.nan)
            row["reversed_at"] = " ".join(p.get("reversed_at", []))
            row["overshoot_difference"] = p.get("overshoot_difference", math.nan)
            if "landing" in p:  # the suite has the landing check (reading.LANDING_CHECK)
                row.update({k: p[k] for k in ("verdict_before_landing", "landing_added_low",
                                              "landing_added_high", "landing")})  # fmt: skip
            out.append(row)
    return out


def conflicts(scopes: Sequence[Scope]) -> list[str]:
    """Sentences on pairs whose answer differs between domains (one wins here, loses there)."""
    per: dict[frozenset[str], dict[str, list[str]]] = {}
    for s in scopes:
        if s.name == ALL:
            continue
        for p in s.pairs:
            w = winner(p)
            if w is not None:
                per.setdefault(frozenset(w), {}).setdefault(w[0], []).append(s.name)
    out = []
    for wins in per.values():
        if len(wins) > 1:
            (a, da), (b, db) = sorted(wins.items())
            out.append(
                f"{a} knows more geometry than {b} on {', '.join(da)}, and {b} more than {a} "
                f"on {', '.join(db)}: the answer depends on the world"
            )
    return out
