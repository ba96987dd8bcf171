"""The scree's run: every method's normalised weights per seed, on ``table1``'s starts."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import write_csv
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.reproduce.scree.analysis import _by_construction, _summary
from smembed.embedding.mds import N_SPECTRUM

TAKES_IMAGE = True
SHARED_WORK = EyeWork
N_COMPONENTS = N_SPECTRUM  # the ten components of the paper's scree


def _weights(report: Any) -> np.ndarray:
    w = np.zeros(N_COMPONENTS)
    got = np.asarray(report.weights[:N_COMPONENTS], dtype=float)
    w[: got.size] = got
    return w


def _collect(config: ReproduceConfig, work: EyeWork) -> dict[str, np.ndarray]:
    """Scree weights, method -> (seeds, 10): scripted methods, then the agents."""
    weights: dict[str, list[np.ndarray]] = {}
    for seed in config.progress_bar(range(config.seeds), desc="scree"):
        reports = dict(work.method_reports(seed))
        reports.update({label: work.agent_run(label, seed).report for label in _eye.AGENTS})
        for m, report in reports.items():
            weights.setdefault(m, []).append(_weights(report))
    return {m: np.stack(v) for m, v in weights.items()}


def run(config: ReproduceConfig, out: Path, work: EyeWork | None = None) -> Summary:
    """Collect the scree weights per method and seed; write the CSV, figure and table."""
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.scree.figures import _figure

    work = EyeWork(config) if work is None else work
    stacked = _collect(config, work)
    mean = {m: v.mean(axis=0) for m, v in stacked.items()}
    sd = {
        m: (v.std(axis=0, ddof=1) if len(v) > 1 else np.zeros(N_COMPONENTS))
        for m, v in stacked.items()
    }
    write_csv(out / "scree.csv", _weight_rows(stacked, mean, sd))
    _figure(mean, work, config.seeds, out / "scree.png")
    return _summary(stacked, mean, work, config.seeds)


def _weight_rows(
    stacked: dict[str, np.ndarray], mean: dict[str, np.ndarray], sd: dict[str, np.ndarray]
) -> list[dict[str, Any]]:
    """One row per method and component: the weight's mean and sd over seeds."""
    return [
        {
            "method": m,
            "component": k + 1,
            "weight_mean": float(mean[m][k]),
            "weight_sd": float(sd[m][k]),
            "n_seeds": len(stacked[m]),
            "by_construction": _by_construction(m),
        }
        for m in stacked
        for k in range(N_COMPONENTS)
    ]
