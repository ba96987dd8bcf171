"""The paper's claim, tested on every world of a run: as the policy improves, the error falls.

Stober, Miikkulainen and Kuipers claim that the Procrustes error of the sensorimotor embedding
falls as the policy improves. A suite run measures every learner on many policies of its
training (a levels-format run: the untrained policy, each level's bracket ends and the final
policy; before: evenly spaced checkpoints), so the claim is tested per world with
:data:`CLAIM_RULE`, declared before any geometry-v3 result was seen.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import REFERENCES, Suite
from smembed.benchmarks.suite.reading import is_bridge, level_quality
from smembed.benchmarks.suite.scores import _by_run, _float, reference_values

#: Declared before any geometry-v3 result was seen (issue 33, item 4).
CLAIM_RULE = (
    "Declared before any geometry-v3 result was seen: on a world, the claim 'the error falls as "
    "the policy improves' is tested on each learner run's embedded policies (a levels-format "
    "run: the untrained one, each level's bracket ends, the final one), by Spearman's rho "
    "between the run's quality and its error across them. It holds where at least 10 runs have "
    "3 or more embedded policies of distinct quality, the median rho is negative and a "
    "two-sided sign test over the runs (rho < 0 against rho > 0) gives p < 0.05; it is refuted "
    "where the median is positive with p < 0.05; otherwise it is not settled, and with fewer "
    "runs it is not testable there."
)
MIN_CLAIM_RUNS = 10


def _rho(q: np.ndarray, e: np.ndarray) -> float:
    from scipy.stats import spearmanr

    ok = np.isfinite(q) & np.isfinite(e)
    if np.unique(q[ok]).size < 3 or np.ptp(e[ok]) == 0:
        return math.nan
    return float(spearmanr(q[ok], e[ok]).statistic)


def run_rhos(
    results: Sequence[dict[str, Any]], trials: dict[str, dict[str, Any]], suite: Suite, measure: str
) -> dict[str, list[float]]:
    """Spearman's rho (quality, error) of every learner run, by experiment."""
    runs = _by_run(results, trials)
    refs = reference_values(runs, ())
    out: dict[str, list[float]] = defaultdict(list)
    for rows in runs.values():
        exp = suite.experiments.get(rows[0]["experiment"])
        if exp is None or rows[0]["algo"] in REFERENCES:
            continue
        ref = refs.get((exp.id, int(_float(rows[0]["seed"]))), {})
        measured = [  # the learner's own policies (a bridge is none it held)
            r for r in rows if int(_float(r.get("embedded", 1)) or 0) and not is_bridge(r)
        ]
        q = np.array([level_quality(r, exp.quality, ref) for r in measured], dtype=float)
        e = np.array([_float(r.get(measure)) for r in measured], dtype=float)
        rho = _rho(q, e)
        if math.isfinite(rho):
            out[exp.id].append(rho)
    return dict(out)


def judge_claim(rhos: Sequence[float]) -> dict[str, Any]:
    """Apply :data:`CLAIM_RULE` to the runs' rhos of one world (or domain)."""
    from scipy.stats import binomtest

    r = np.asarray([x for x in rhos if math.isfinite(x)], dtype=float)
    neg, pos = int((r < 0).sum()), int((r > 0).sum())
    out: dict[str, Any] = {"runs": int(r.size), "negative": neg, "positive": pos}
    out["median_rho"] = float(np.median(r)) if r.size else math.nan
    out["p"] = float(binomtest(neg, neg + pos, 0.5).pvalue) if neg + pos else math.nan
    if r.size < MIN_CLAIM_RUNS:
        out["verdict"] = "not testable"
    elif out["median_rho"] < 0 and out["p"] < 0.05:
        out["verdict"] = "held"
    elif out["median_rho"] > 0 and out["p"] < 0.05:
        out["verdict"] = "refuted"
    else:
        out["verdict"] = "not settled"
    return out


def claim_table(
    results: Sequence[dict[str, Any]], trials: dict[str, dict[str, Any]], suite: Suite
) -> list[dict[str, Any]]:
    """Per world and measure, the claim's verdict (:data:`CLAIM_RULE`); grids pooled too.

    The worlds are the experiments; the GridWorld experiments (``grid/...``) are also judged
    together as ``grid (all)``, as the paper's Figure 1 is one claim about grids.
    """
    out = []
    for m in suite.measures:
        rhos = run_rhos(results, trials, suite, m)
        groups: dict[str, list[float]] = {e: rhos.get(e, []) for e in suite.experiments}
        grids = [e for e in suite.experiments if e.startswith("grid/")]
        if len(grids) > 1:
            groups["grid (all)"] = [x for e in grids for x in rhos.get(e, [])]
        for world, values in groups.items():
            out.append({"world": world, "measure": m, **judge_claim(values)})
    return out
