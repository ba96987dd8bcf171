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

from smembed.benchmarks.suite.definition import ORACLE, RANDOM, REFERENCES, Suite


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
