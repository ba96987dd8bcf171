"""Per-trial scores from the results table, and the normalised geometry score.

For each finished trial (its rows in checkpoint order):

- ``quality``: the experiment's quality column at the last checkpoint (``optimality``, the SPL,
  on GridWorld; ``mean_score`` on RovingEye), and ``final_success_rate``, ``final_optimality``,
  ``final_mean_score``;
- per measure ``m`` of the suite (error columns, lower is better): ``final_<m>``, ``auc_<m>``
  (mean of ``m`` over training progress: the area under ``m`` against timesteps / final
  timesteps, in [0, 1], by the trapezoid rule; LSPI counts policy iterations; a reference has
  one row, its AUC is its final value) and ``spearman_<m>``
  (Spearman's rho between quality and ``m`` across the checkpoints; negative: the error falls
  as the policy improves; empty when either is constant);
- ``score_<m>``: the normalised geometry score
  ``(E_random - E) / (E_random - E_oracle)`` with ``E`` the trial's final ``m`` and
  ``E_random``, ``E_oracle`` the references' final ``m`` on the same experiment and seed, so on
  the same starts (the mean over seeds where that seed's reference is missing): 0 is the random
  walk, 1 the oracle (like human-normalised Atari scores). Above 1 is
  possible (an embedding closer to the truth than the oracle's); undefined (empty) where the
  references do not differ. The references' own scores are 0 and 1 by construction and are kept
  out of every ordering. ``geometry_score`` is ``score_`` of the suite's first measure.

A new measure is a new name in the suite's ``measures`` (a column the callback writes): nothing
else changes.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import NORMALIZED, ORACLE, RANDOM, REFERENCES, Suite


def _float(v: Any) -> float:
    if v is None or v == "":
        return math.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def trial_scores(
    rows: Sequence[dict[str, Any]], quality: str, measures: Sequence[str]
) -> dict[str, Any]:
    """Scores of one trial from its rows (any order; sorted by checkpoint here)."""
    from scipy.stats import spearmanr

    rows = sorted(rows, key=lambda r: int(_float(r.get("checkpoint")) or 0))
    last = rows[-1]
    out: dict[str, Any] = {
        "experiment": last["experiment"],
        "algo": last["algo"],
        "seed": int(_float(last["seed"])),
        "n_checkpoints": len(rows),
        "final_timesteps": int(_float(last.get("timesteps")) or 0),
        "quality": _float(last.get(quality)),
    }
    for col in ("success_rate", "optimality", "mean_score"):
        out[f"final_{col}"] = _float(last.get(col))
    q = np.array([_float(r.get(quality)) for r in rows])
    steps = np.array([_float(r.get("timesteps")) for r in rows])
    top = np.nanmax(steps) if np.isfinite(steps).any() else math.nan
    progress = steps / top if top and math.isfinite(top) and top > 0 else np.full(len(rows), np.nan)
    for m in measures:
        e = np.array([_float(r.get(m)) for r in rows])
        out[f"final_{m}"] = float(e[-1])
        ok = np.isfinite(e) & np.isfinite(progress)
        if ok.sum() >= 2 and np.ptp(progress[ok]) > 0:
            out[f"auc_{m}"] = float(np.trapezoid(e[ok], progress[ok]) / np.ptp(progress[ok]))
        else:
            out[f"auc_{m}"] = float(e[-1])
        both = np.isfinite(e) & np.isfinite(q)
        rho = math.nan
        if both.sum() >= 3 and np.ptp(e[both]) > 0 and np.ptp(q[both]) > 0:
            rho = float(spearmanr(q[both], e[both]).statistic)
        out[f"spearman_{m}"] = rho
    return out


def score_table(
    results: Sequence[dict[str, Any]],
    trials: dict[str, dict[str, Any]],
    suite: Suite,
) -> list[dict[str, Any]]:
    """One row of scores per finished trial, normalised against the references.

    Parameters
    ----------
    results : rows of ``results.csv``
    trials : ``trials.csv`` as id -> row; only ``done`` trials are scored
    suite : the suite the folder was made with (quality column per experiment, measures)
    """
    by_trial: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in results:
        by_trial[r["trial"]].append(r)
    scored = []
    for tid, rows in by_trial.items():
        if trials.get(tid, {}).get("status") != "done" or not rows:
            continue
        exp = suite.experiments.get(rows[0]["experiment"])
        if exp is None:
            continue
        scored.append(trial_scores(rows, exp.quality, suite.measures))
    refs: dict[tuple[str, str, str], dict[int, float]] = defaultdict(dict)
    for s in scored:
        if s["algo"] in REFERENCES:
            for m in suite.measures:
                refs[(s["experiment"], s["algo"], m)][s["seed"]] = s[f"final_{m}"]
    for s in scored:
        for m in suite.measures:
            lo = _reference(refs.get((s["experiment"], RANDOM, m)), s["seed"])
            hi = _reference(refs.get((s["experiment"], ORACLE, m)), s["seed"])
            span = lo - hi
            ok = math.isfinite(span) and abs(span) > 1e-9
            s[f"score_{m}"] = (lo - s[f"final_{m}"]) / span if ok else math.nan
        s["geometry_score"] = s[f"score_{suite.measures[0]}"]
    return scored


def _reference(by_seed: dict[int, float] | None, seed: int) -> float:
    """Return the reference's error on this seed's starts (else the mean over seeds)."""
    if not by_seed:
        return math.nan
    if seed in by_seed and math.isfinite(by_seed[seed]):
        return by_seed[seed]
    v = [x for x in by_seed.values() if math.isfinite(x)]
    return float(np.mean(v)) if v else math.nan


# -- the competence format (geometry-v1) ---------------------------------------------------------
#: Competent runs a (learner, experiment) cell needs before it is ranked or given a verdict.
#: Declared with the format, before any v1 result was seen (issue 19, item 6).
MIN_RUNS = 5


def _by_run(
    results: Sequence[dict[str, Any]], trials: dict[str, dict[str, Any]]
) -> dict[tuple[str, str], list[dict[str, Any]]]:
    """Rows of every done trial, one run per trial (the band: one run per draw)."""
    from smembed.benchmarks.suite.trial import DRAW

    runs: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in results:
        if trials.get(r["trial"], {}).get("status") == "done":
            draw = r.get(DRAW)
            runs[(r["trial"], "" if draw is None or draw == "" else str(draw))].append(r)
    return runs


def reference_values(
    runs: dict[tuple[str, str], list[dict[str, Any]]], measures: Sequence[str]
) -> dict[tuple[str, int], dict[str, float]]:
    """Return the random walk's and the oracle's mean score and errors per (experiment, seed).

    From :func:`_by_run`'s runs: each reference's last row on the trial's own starts (not the
    oracle's fresh-start draws), as ``random_score``, ``oracle_<measure>``, ...
    """
    refs: dict[tuple[str, int], dict[str, float]] = defaultdict(dict)
    for (_, draw), rows in runs.items():
        last = max(rows, key=lambda r: int(_float(r.get("checkpoint")) or 0))
        if last["algo"] in (RANDOM, ORACLE) and not draw:
            key = (last["experiment"], int(_float(last["seed"])))
            refs[key][f"{last['algo']}_score"] = _float(last.get("mean_score"))
            for m in measures:
                refs[key][f"{last['algo']}_{m}"] = _float(last.get(m))
    return refs


def _batch(algo: str) -> bool:
    """Whether ``algo`` learns from a batch collected before its first update (LSPI).

    Its rows' ``timesteps`` count policy iterations, not environment steps.
    """
    from smembed.agents.registry import resolve_algorithm

    try:
        return bool(getattr(resolve_algorithm(algo), "batch_learning", False))
    except (ValueError, ImportError):  # a learner this machine cannot import: steps as recorded
        return False


def _quality(row: dict[str, Any], kind: str, ref: dict[str, float]) -> float:
    """Return the row's quality (``normalized_score``: against the random walk and the oracle)."""
    if kind != NORMALIZED:
        return _float(row.get(kind))
    lo, hi = ref.get("random_score", math.nan), ref.get("oracle_score", math.nan)
    span = hi - lo
    if not (math.isfinite(span) and abs(span) > 1e-12):
        return math.nan
    return (_float(row.get("mean_score")) - lo) / span


def _competent_run(
    rows: list[dict[str, Any]],
    kind: str,
    threshold: float,
    ref: dict[str, float],
    measures: Sequence[str],
    reference: bool,
) -> dict[str, Any]:
    """Score one run at competence and at its final checkpoint (:func:`competence_table`)."""
    rows = sorted(rows, key=lambda r: int(_float(r.get("checkpoint")) or 0))
    out = trial_scores(rows, kind if kind != NORMALIZED else "mean_score", measures)
    q = np.array([_quality(r, kind, ref) for r in rows])
    steps = np.array([_float(r.get("timesteps")) for r in rows])
    out["quality"] = float(q[-1])
    out[f"final_{NORMALIZED}"] = _quality(rows[-1], NORMALIZED, ref)
    hit = np.flatnonzero(np.isfinite(q) & (q >= threshold))
    out["competent"] = bool(hit.size)
    out["competence_checkpoint"] = int(hit[0]) if hit.size else math.nan
    out["steps_to_competence"] = float(steps[hit[0]]) if hit.size else math.nan
    out["censored_at"] = math.nan if hit.size else float(steps[-1])
    for m in measures:
        e_random = ref.get(f"random_{m}", math.nan)
        e = np.array([_float(r.get(m)) for r in rows])
        ok = math.isfinite(e_random) and e_random > 1e-12
        score = 1.0 - e / e_random if ok else np.full(len(rows), np.nan)
        out[f"random_{m}"] = e_random
        at: int | None = len(rows) - 1
        if not reference:  # references: their own (single) checkpoint, competent or not
            later = [i for i in (range(hit[0], len(rows)) if hit.size else []) if np.isfinite(e[i])]
            at = later[0] if later else None
        out[f"score_{m}"] = float(score[at]) if at is not None else math.nan
        final_ok = reference or (hit.size and np.isfinite(e[-1]))
        out[f"final_score_{m}"] = float(score[-1]) if final_ok else math.nan
    m0 = measures[0]
    out["geometry_score"] = out[f"score_{m0}"]
    out["final_geometry_score"] = out[f"final_score_{m0}"]
    return out


def competence_table(
    results: Sequence[dict[str, Any]],
    trials: dict[str, dict[str, Any]],
    suite: Suite,
) -> list[dict[str, Any]]:
    """One row of scores per finished run of a competence-format suite (geometry-v1).

    A run is a trial; the optimal-policy band's trial gives one run per draw (``draw``).
    Per run, besides :func:`trial_scores`' columns:

    - ``quality``: the experiment's quality at the last checkpoint; ``normalized_score`` is
      ``(mean_score - S_random) / (S_oracle - S_random)`` with the references' mean scores on the
      same experiment and seed (0 = random walk, 1 = oracle);
    - ``competent``, ``competence_checkpoint``, ``steps_to_competence``: the first checkpoint
      whose quality is at or above the experiment's ``competence`` and its timesteps (empty, and
      ``censored_at`` the final timesteps, when it never got there). A batch learner (LSPI,
      ``batch_learning``) collects its whole budget of samples before its first iteration and
      its ``timesteps`` count iterations: its steps to competence are that budget (the samples
      it had when it became competent), its ``censored_at`` too;
    - per measure ``m``: ``score_m = 1 - E / E_random`` read at the first checkpoint at or after
      competence with a finite error, ``final_score_m`` at the last checkpoint; both empty for a
      run that never became competent. ``E_random`` (``random_m``) is the random walk's error on
      the same experiment and seed, so on the same starts: 0 = the random walk, 1 = perfect
      recovery (error 0). References are scored at their single checkpoint whatever their
      quality (the random walk's 0 is true by construction);
    - ``geometry_score`` / ``final_geometry_score``: the first measure's.
    """
    runs = _by_run(results, trials)
    batch = {a: _batch(a) for a in {rows[0]["algo"] for rows in runs.values()} - set(REFERENCES)}
    refs = reference_values(runs, suite.measures)
    scored = []
    for (_, draw), rows in runs.items():
        exp = suite.experiments.get(rows[0]["experiment"])
        if exp is None:
            continue
        algo = rows[0]["algo"]
        ref = refs.get((exp.id, int(_float(rows[0]["seed"]))), {})
        threshold = exp.competence if exp.competence is not None else math.inf
        s = _competent_run(rows, exp.quality, threshold, ref, suite.measures, algo in REFERENCES)
        s["draw"] = int(draw) if draw else ""
        s["budget"] = int(_float(rows[0].get("budget")) or 0)
        if batch.get(algo):  # env steps: the samples collected before the first iteration
            for col in ("steps_to_competence", "censored_at"):
                if math.isfinite(s[col]):
                    s[col] = float(s["budget"])
        scored.append(s)
    return scored
