"""Per-run reads at quality levels, the margin and the verdict rule (the levels format, v3).

A learner's trial in a suite with ``reading`` (geometry-v3) is measured by
:class:`embedding.reading.LevelReadingCallback`: quality on the policy snapshots a bisection
asks for, the embedding on each level's bracket ends, the untrained and the final policy. This
module reads those rows back, at report time:

- **a run's read at a level** (:func:`run_reads`): the bracket of its evaluated snapshots
  (:func:`embedding.reading.bracket`: the last snapshot below the level and the first at or above
  it), and per measure ``m`` the geometry ``1 - E / E_random`` interpolated in quality to exactly
  the level (:func:`embedding.reading.interpolate`); ``E_random`` is the random walk's error on
  the same experiment and seed, so on the same starts. Also on every other snapshot (``_half``
  columns: the re-read with half the snapshots) and, for diagnostics, at the bracket's upper end
  (``direct_``: what a read at the first snapshot at or above the level would give). A run that
  never reaches a level is censored there (``reached_<level>`` false, ``censored_at``);
- **the margin** (:data:`MARGIN`): the yardstick under which two learners are within the
  spread is the largest of the optimal-policy band's 5-95 % width, the 5-95 % width of the
  oracle's geometry over fresh draws of starts (the measurement's own spread: the same policy on
  other starts), and a floor;
- **the verdict rule** (:data:`RULE`), and for suites with ``reading.spacing_check``
  (geometry-v4) the **spacing check** (:data:`SPACING_RULE`, :func:`check_spacing`): a verdict
  must also hold on the reads with every other snapshot.

The margin and the rule were declared here before any geometry-v3 result was seen; the spacing
check after v3's and before any v4 result.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import (
    BAND,
    NORMALIZED,
    ORACLE,
    REFERENCES,
    Experiment,
    Suite,
)
from smembed.benchmarks.suite.scores import _batch, _by_run, _float, reference_values
from smembed.embedding.bridges import is_bridge_row, narrow
from smembed.embedding.reading import bracket, read_curve

#: Declared before any geometry-v3 result was seen (issue 28, item 3).
MARGIN = (
    "Declared before any geometry-v3 result was seen: two learners are within the spread at a "
    "level when their IQM geometry differs by less than the largest of (a) the optimal-policy "
    "band's 5-95 % width over the experiments compared (tie-breaks), (b) the 5-95 % width of "
    "the IQM of the oracle measured on fresh draws of starts over the same experiments (the "
    "measurement's own spread: the same policy on other starts), and (c) the floor of the "
    "suite's margin (0.01 on the 0 = random walk, 1 = perfect recovery scale: differences below "
    "a hundredth of the scale are never a verdict, even where (a) and (b) have no width)."
)
#: Declared before any geometry-v3 result was seen (issue 28, item 4).
RULE = (
    "Declared before any geometry-v3 result was seen: X knows more geometry than Y when, at "
    "the primary level, both have at least 5 runs that reached it on the experiments compared, "
    "the 95 % interval of P(X > Y) lies above 0.5 and the 95 % interval of the IQM difference "
    "lies above the margin (the difference clears the margin, not only its point estimate); "
    "a point difference smaller than the margin is within the spread; "
    "and, at each level adjacent to the primary one (the next lower and the next higher) where "
    "both are ranked on those experiments, the IQM difference is not negative (the ordering "
    "does not reverse), with at least one adjacent level checked. A verdict that holds at the "
    "primary level but reverses at an adjacent level, or that no adjacent level can check, is "
    "printed as depending on the level, never as knowing more."
)
#: Declared on 2026-12-24, after geometry-v3's verdicts were seen and before any geometry-v4
#: result (issue 28: v3's re-read with half the snapshots changed 4 of its 15 verdicts over
#: every experiment). A suite turns it on with ``reading.spacing_check``.
SPACING_RULE = (
    "Declared on 2026-12-24, before any geometry-v4 result was seen: a verdict of knowing more "
    "is printed only where RULE gives the same verdict on the reads with every snapshot and on "
    "the reads with every other snapshot (half of them: the same runs, read from coarser "
    "brackets). Where the two differ the pair is printed as depending on the snapshot spacing, "
    "never as knowing more. Hence no printed verdict differs on the re-read with half the "
    "snapshots: that is true by construction, and the report says how many verdicts the check "
    "withheld instead."
)
SPACING = "depends on the snapshot spacing"
#: Declared on 2026-12-24, after LANDING_RULE's figures were seen on v3, v4 and the bridges
#: runs and before this check was computed on any verdict. A suite turns it on with
#: ``reading.landing_check``; the report of one without it says what it would withhold.
LANDING_CHECK = (
    "Declared on 2026-12-24, after the within-run figures of LANDING_RULE were seen and before "
    "this check was computed on any verdict: a verdict of knowing more is printed only where "
    "it clears the margin after the most that the reading's own dependence on where a "
    "snapshot landed could have added to it. For a pair X, Y at the primary level, D is the "
    "mean of q_hi - level over X's runs that reached the primary level on the experiments "
    "compared minus the same over Y's. [bl, bh] is the 95 % interval of LANDING_RULE's "
    "within-run slope at the primary level in the pair's scope (its domain; every domain for "
    "the scope over every experiment), or over every domain where the scope has fewer than 20 "
    "runs whose upper ends differ; where that has fewer too, the check cannot be made and the "
    "verdict stands, counted as unchecked. The reading could have added between "
    "min(0, bl D, bh D) and max(0, bl D, bh D) to the difference X - Y: X knows more stands "
    "only where the IQM difference's lower bound minus max(0, bl D, bh D) is at least the "
    "margin, Y knows more only where its upper bound minus min(0, bl D, bh D) is at most minus "
    "the margin; otherwise the pair is printed as depending on where the snapshots landed, "
    "never as knowing more."
)
LANDING = "depends on where the snapshots landed"
#: Declared on 2026-12-24, before any within-run figure was computed on any suite (issue 28:
#: the pooled rho between where a read's snapshot landed and the read mixes the reading's own
#: dependence with what differs between runs).
LANDING_RULE = (
    "Declared on 2026-12-24, before any within-run figure was computed on any suite: the "
    "reading's own dependence on where a snapshot landed is measured within runs. A run read "
    "on every snapshot and on every other snapshot (the _half read) is the same training, "
    "learner and seed read from two brackets; where its first crossing is at an odd snapshot "
    "the two brackets' upper ends land at different qualities. Over the learners' runs that "
    "reached a level on both reads with q_hi_half != q_hi, the within-run rho is Spearman's "
    "rho between q_hi_half - q_hi and read_half - read, and the within-run slope is the "
    "Theil-Sen slope of the second on the first with its 95 % interval. The between-run slope "
    "is the Theil-Sen slope of the read on q_hi - level after subtracting each (learner, "
    "experiment) cell's medians (cells of 3 or more runs): what a reading that made the "
    "pooled dependence would show within runs too. Per level and domain with at least 20 "
    "such runs, the read is free of its landing point where |within-run rho| <= 0.15 and the "
    "within-run slope's interval excludes the between-run slope (the test could have seen "
    "the between-run dependence); it depends on it where the interval excludes 0 on the side "
    "of the between-run slope; otherwise it is undecided. Where the read is free of its "
    "landing point, the pooled rho (issue 28's target |rho| <= 0.15) says how the runs differ "
    "(runs that jump further past a level know more or less there), not how they are read."
)
#: A verdict of knowing more with the pair turned round (X for Y).
FLIP = {"X knows more": "Y knows more", "Y knows more": "X knows more"}


def check_spacing(pairs: list[dict[str, Any]], half: Sequence[dict[str, Any]]) -> None:
    """Apply :data:`SPACING_RULE` to ``pairs`` in place, against the same pairs on ``half``.

    Each pair keeps ``verdict_all`` (the verdict before the check) and ``verdict_half`` (the
    half read's verdict, oriented as the pair; absent: not ranked there).
    """
    by_key = {(p["x"], p["y"]): p["verdict"] for p in half}
    for p in pairs:
        v_half = by_key.get((p["x"], p["y"]))
        if v_half is None and (p["y"], p["x"]) in by_key:
            v_half = FLIP.get(by_key[(p["y"], p["x"])], by_key[(p["y"], p["x"])])
        p["verdict_all"] = p["verdict"]
        p["verdict_half"] = v_half if v_half is not None else "not ranked on every other snapshot"
        if p["verdict"] in FLIP and p["verdict_half"] != p["verdict"]:
            p["verdict"] = SPACING


def check_landing(pairs: list[dict[str, Any]], interval: tuple[float, float] | None) -> None:
    """Apply :data:`LANDING_CHECK` to ``pairs`` in place.

    ``interval``: the within-run slope's 95 % interval ``(bl, bh)`` of the pairs' scope
    (:func:`~smembed.benchmarks.suite.leaderboard.landing.slope_interval`), None where it
    cannot be had. Each pair keeps ``verdict_before_landing``, ``landing_added_low`` and
    ``landing_added_high`` (what the reading could have added to X - Y) and ``landing``
    (``unchecked`` for a verdict of knowing more the check could not test).
    """
    for p in pairs:
        p["verdict_before_landing"], p["landing"] = p["verdict"], ""
        d = _float(p.get("overshoot_difference"))
        if interval is None or not math.isfinite(d):
            p["landing_added_low"] = p["landing_added_high"] = math.nan
            p["landing"] = "unchecked" if p["verdict"] in FLIP else ""
            continue
        low = min(0.0, interval[0] * d, interval[1] * d)
        high = max(0.0, interval[0] * d, interval[1] * d)
        p["landing_added_low"], p["landing_added_high"] = low, high
        if (p["verdict"] == "X knows more" and p["difference_low"] - high < p["margin"]) or (
            p["verdict"] == "Y knows more" and p["difference_high"] - low > -p["margin"]
        ):
            p["verdict"] = LANDING


#: Column suffix of a read on every ``stride``-th snapshot.
SUFFIX = {1: "", 2: "_half"}


def level_quality(row: dict[str, Any], kind: str, ref: dict[str, float]) -> float:
    """Return a row's quality; ``normalized_score`` is against the random walk and the oracle.

    The trial's own reference scores (``ref_random_score``, ``ref_oracle_score``, written by a
    learner's trial: what its bisection used) come first, the reference trials' otherwise.
    """
    if kind != NORMALIZED:
        return _float(row.get(kind))
    lo = _float(row.get("ref_random_score"))
    hi = _float(row.get("ref_oracle_score"))
    if not (math.isfinite(lo) and math.isfinite(hi)):
        lo, hi = ref.get("random_score", math.nan), ref.get("oracle_score", math.nan)
    span = hi - lo
    if not (math.isfinite(span) and abs(span) > 1e-12):
        return math.nan
    return (_float(row.get("mean_score")) - lo) / span


def is_bridge(row: dict[str, Any]) -> bool:
    """Whether a row is a bridge's (:func:`embedding.bridges.is_bridge_row`), not a snapshot's."""
    return is_bridge_row(row)


def is_embedded(row: dict[str, Any]) -> bool:
    """Whether a row holds an embedding: ``embedded`` 1, or no ``embedded`` value at all.

    Only a levels trial's quality-only rows say 0; a reference's rows leave the column empty in
    ``results.csv`` (read back as ``""``), and rows written before the levels format lack it.
    """
    value = _float(row.get("embedded"))
    return not math.isfinite(value) or value != 0


def _score(row: dict[str, Any] | None, m: str, e_random: float) -> float:
    """``1 - E / E_random`` of an embedded row (NaN for a quality-only or missing row)."""
    if row is None or not is_embedded(row):
        return math.nan
    e = _float(row.get(m))
    return 1.0 - e / e_random if math.isfinite(e_random) and e_random > 1e-12 else math.nan


def run_reads(
    rows: list[dict[str, Any]],
    exp: Experiment,
    ref: dict[str, float],
    measures: Sequence[str],
    reference: bool = False,
    bridged: bool = False,
) -> dict[str, Any]:
    """Read one run at each of the experiment's levels (module docstring).

    Returns
    -------
    dict
        ``experiment``, ``algo``, ``seed``, ``budget``, ``final_timesteps``, ``quality`` (final),
        ``start_quality``, ``n_evaluated`` and ``n_embedded`` (snapshots), ``n_bridges``; per
        measure ``start_score_<m>`` (the untrained policy),
        ``final_score_<m>``; per level ``L`` and suffix ``s`` (``""``, ``"_half"``):
        ``reached_L{s}``, ``steps_L{s}``, ``q_lo_L{s}``, ``q_hi_L{s}``, ``score_<m>_L{s}``; per
        level ``direct_<m>_L``; ``unreadable`` (bracket ends without an embedding: a damaged or
        foreign folder). With ``bridged`` (``reading.bridge_steps``) the reads are between
        brackets narrowed by the bridges (:func:`_read_level`), and ``q_read_L{s}``.
    """
    bridges = [r for r in rows if is_bridge(r)]
    rows = sorted((r for r in rows if not is_bridge(r)), key=_checkpoint)
    by_index = {int(_float(r["checkpoint"])): r for r in rows}
    q = {i: level_quality(r, exp.quality, ref) for i, r in by_index.items()}
    last_i = max(by_index)
    first, last = by_index[min(by_index)], by_index[last_i]
    e_random = {m: ref.get(f"random_{m}", math.nan) for m in measures}
    out: dict[str, Any] = {
        "experiment": last["experiment"],
        "algo": last["algo"],
        "seed": int(_float(last["seed"])),
        "budget": int(_float(last.get("budget")) or 0),
        "final_timesteps": int(_float(last.get("timesteps")) or 0),
        "quality": q[last_i],
        "start_quality": q[min(by_index)],
        "n_evaluated": len(rows),
        "n_embedded": sum(1 for r in rows if is_embedded(r)),
        "n_bridges": len(bridges),
        "unreadable": 0,
    }
    for m in measures:
        out[f"random_{m}"] = e_random[m]
        out[f"start_score_{m}"] = _score(first, m, e_random[m])
        out[f"final_score_{m}"] = _score(last, m, e_random[m])
    segments = _segments(bridges, exp.quality, ref) if bridged and not reference else None
    for name, level in exp.levels.items():
        for stride, sfx in SUFFIX.items():
            _read_level(out, by_index, q, (name, level, stride, sfx), e_random, reference, segments)
    out["censored_at"] = (
        math.nan if all(out[f"reached_{n}"] for n in exp.levels) else float(out["final_timesteps"])
    )
    return out


def _checkpoint(row: dict[str, Any]) -> int:
    return int(_float(row.get("checkpoint")) or 0)


Segments = dict[tuple[int, int], list[tuple[float, float, dict[str, Any]]]]


def _segments(bridges: list[dict[str, Any]], kind: str, ref: dict[str, float]) -> Segments:
    """Return the bridges by segment, ``(lower, upper) -> [(alpha, quality, row), ...]``."""
    on: Segments = defaultdict(list)
    for r in bridges:
        on[(int(_float(r["bridge_lo"])), int(_float(r["bridge_hi"])))].append(
            (_float(r["bridge_alpha"]), level_quality(r, kind, ref), r)
        )
    return on


def _read_level(
    out: dict[str, Any],
    by_index: dict[int, dict[str, Any]],
    q: dict[int, float],
    at: tuple[str, float, int, str],
    e_random: dict[str, float],
    reference: bool,
    segments: Segments | None = None,
) -> None:
    """Fill one level's columns of :func:`run_reads` (a reference: its single checkpoint).

    With ``segments`` (a bridged suite) the bracket is first narrowed by the bridges on its
    segment (:func:`embedding.bridges.narrow`, as the trial's callback did): the read is
    between the narrowed ends, with the segment's bridges among the cubic's points, and
    ``q_read_<level>`` is the narrowed upper end's quality.
    """
    name, level, stride, sfx = at
    b = bracket(q, level, 1 if reference else stride, max(by_index))
    key = f"{name}{sfx}"
    out[f"reached_{key}"] = b.upper is not None
    out[f"steps_{key}"] = math.nan
    out[f"q_lo_{key}"] = out[f"q_hi_{key}"] = math.nan
    if segments is not None:
        out[f"q_read_{key}"] = math.nan
    for m in e_random:
        out[f"score_{m}_{key}"] = math.nan
        if not sfx:
            out[f"direct_{m}_{name}"] = math.nan
    if reference:  # read at its own quality, whatever the level (references are not ranked)
        row = by_index[max(by_index)]
        for m in e_random:
            out[f"score_{m}_{key}"] = _score(row, m, e_random[m])
        return
    if b.upper is None:
        return
    hi = by_index[b.upper]
    out[f"steps_{key}"] = _float(hi.get("timesteps"))
    out[f"q_hi_{key}"] = q[b.upper]
    out[f"q_lo_{key}"] = q[b.lower] if b.lower is not None else math.nan
    # the two points read between, and the bridges among the cubic's points
    upper, lower, found = (q[b.upper], hi), None, []
    if b.lower is not None:
        lower = (q[b.lower], by_index[b.lower])
        if segments is not None:
            found = segments.get((b.lower, b.upper), [])
            a_lo, a_hi = narrow(level, lower[0], upper[0], [(a, qa) for a, qa, _ in found])
            point = {0.0: lower, 1.0: upper, **{a: (qa, r) for a, qa, r in found}}
            lower, upper = point[a_lo], point[a_hi]
    if segments is not None:
        out[f"q_read_{key}"] = upper[0]
    last = max(by_index)
    grid = [i for i in by_index if i % stride == 0 or i == last]
    for m, e_r in e_random.items():
        g_hi = _score(upper[1], m, e_r)
        if lower is None:  # the first snapshot is already at the level: read there
            g = g_hi
        else:
            ends = (lower[0], _score(lower[1], m, e_r), upper[0], g_hi)
            points = [(q[i], _score(by_index[i], m, e_r)) for i in grid]
            points += [(qa, _score(r, m, e_r)) for _, qa, r in found]
            g = read_curve(level, [p[0] for p in points], [p[1] for p in points], ends)
        if not math.isfinite(g) and m == next(iter(e_random)):
            out["unreadable"] += 1
        out[f"score_{m}_{key}"] = g
        if not sfx:
            out[f"direct_{m}_{name}"] = _score(hi, m, e_r)


def level_table(
    results: Sequence[dict[str, Any]],
    trials: dict[str, dict[str, Any]],
    suite: Suite,
) -> list[dict[str, Any]]:
    """One row of reads per finished run (:func:`run_reads`); band draws are runs of their own.

    The oracle's fresh-start draws (its rows with a ``draw``: the oracle on another draw of
    starts, for the margin) are runs with ``algo`` ``oracle`` and their ``draw``.
    """
    runs = _by_run(results, trials)
    batch = {a: _batch(a) for a in {rows[0]["algo"] for rows in runs.values()} - set(REFERENCES)}
    refs = reference_values(runs, suite.measures)
    out = []
    for (_, draw), rows in runs.items():
        exp = suite.experiments.get(rows[0]["experiment"])
        if exp is None:
            continue
        algo = rows[0]["algo"]
        ref = refs.get((exp.id, int(_float(rows[0]["seed"]))), {})
        s = run_reads(rows, exp, ref, suite.measures, algo in REFERENCES, suite.bridged)
        s["draw"] = int(draw) if draw else ""
        if batch.get(algo):  # LSPI: its timesteps count iterations; its samples are the budget
            for key in [k for k in s if k.startswith("steps_")]:
                if math.isfinite(s[key]):
                    s[key] = float(s["budget"])
        out.append(s)
    return out


def at_level(reads: list[dict[str, Any]], level: str, measures: Sequence[str]) -> list[dict]:
    """Return the reads at one level as the competence format's per-run scores (for build).

    ``competent`` is "reached the level", ``score_<m>`` the read there, ``steps_to_competence``
    its steps; the fresh-start draws of the oracle are left out (they are the margin's).
    """
    out = []
    for s in reads:
        if s["algo"] == ORACLE and s["draw"] != "":
            continue
        row = {k: s[k] for k in ("experiment", "algo", "seed", "quality", "draw", "budget")}
        row["competent"] = bool(s[f"reached_{level}"])
        row["steps_to_competence"] = s[f"steps_{level}"]
        for m in measures:
            row[f"score_{m}"] = s[f"score_{m}_{level}"]
            row[f"final_score_{m}"] = s[f"final_score_{m}"]
        out.append(row)
    return out


def fresh_strata(
    reads: list[dict[str, Any]], measure: str, experiments: Sequence[str]
) -> list[list[float]]:
    """Return the oracle's geometry on fresh draws of starts, one stratum per (experiment, seed)."""
    strata: dict[tuple[str, int], list[float]] = defaultdict(list)
    for s in reads:
        if s["algo"] == ORACLE and s["draw"] != "" and s["experiment"] in experiments:
            strata[(s["experiment"], s["seed"])].append(s[f"final_score_{measure}"])
    return list(strata.values())


def margin(band_width: float, fresh_width: float, floor: float) -> tuple[float, str]:
    """Return the margin of :data:`MARGIN` and which yardstick set it."""
    parts = {"band": band_width, "fresh starts": fresh_width, "floor": floor}
    finite = {k: v for k, v in parts.items() if math.isfinite(v)}
    which = max(finite, key=lambda k: finite[k])
    return finite[which], which


def iqm_difference(x: Sequence[Any], y: Sequence[Any]) -> float:
    """IQM of X's runs minus Y's over the same tasks (non-finite runs dropped)."""
    from smembed.benchmarks.suite.stats import iqm

    a = np.concatenate([np.asarray(t, float) for t in x]) if x else np.array([])
    b = np.concatenate([np.asarray(t, float) for t in y]) if y else np.array([])
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    return iqm(a) - iqm(b) if a.size and b.size else math.nan


def survives(primary: str, adjacent: dict[str, float], x_ahead: bool) -> tuple[str, list[str]]:
    """Apply :data:`RULE`'s second part to a verdict at the primary level.

    Parameters
    ----------
    primary : the verdict at the primary level (``X knows more``, ``Y knows more``, ...)
    adjacent : adjacent level name -> IQM difference X - Y there (NaN: not ranked there)
    x_ahead : whether the primary verdict favours X

    Returns
    -------
    verdict, reversed_at
    """
    if primary not in ("X knows more", "Y knows more"):
        return primary, []
    checked = {k: v for k, v in adjacent.items() if math.isfinite(v)}
    sign = 1.0 if x_ahead else -1.0
    reversed_at = [k for k, v in checked.items() if sign * v < 0]
    if reversed_at or not checked:
        return "depends on the level", reversed_at
    return primary, []


#: Levels adjacent to ``primary`` in value order (the next lower and the next higher).
def adjacent_levels(levels: dict[str, float], primary: str) -> list[str]:
    """Return the names of the levels next to ``primary`` in rising order of value."""
    names = [k for k, _ in sorted(levels.items(), key=lambda kv: kv[1])]
    i = names.index(primary)
    return [names[j] for j in (i - 1, i + 1) if 0 <= j < len(names)]


__all__ = [
    "BAND",
    "FLIP",
    "LANDING",
    "LANDING_CHECK",
    "LANDING_RULE",
    "MARGIN",
    "RULE",
    "SPACING",
    "SPACING_RULE",
    "adjacent_levels",
    "at_level",
    "check_landing",
    "check_spacing",
    "fresh_strata",
    "iqm_difference",
    "is_embedded",
    "level_quality",
    "level_table",
    "margin",
    "run_reads",
    "survives",
]
