"""``scree``: normalised weight of the first ten components (the paper's Figure 3).

Every method of ``table1`` (the paper's, the extra ballistic one and the SB3 agents) on the same
evaluation starts, mean over seeds; ``--image`` runs it on another image. The ballistic
methods embed 2-D jumps, so their weight beyond two components is 0 for any set of jumps: true
by construction, shown and left out of the verdict.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, write_csv
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.embedding.mds import N_SPECTRUM

CLAIM = (
    "A compact representation (ballistic trajectories) has a small number of high-weight "
    "components; MDS on sensor distances has a less concentrated weight distribution."
)
TAKES_IMAGE = True
SHARED_WORK = EyeWork
N_COMPONENTS = N_SPECTRUM  # the ten components of the paper's scree
#: The verdict's measure, fixed before any run: the weight beyond the poses' dimension.
POSE_DIMENSION = 2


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


def _by_construction(method: str) -> bool:
    return "ballistic" in method


def run(config: ReproduceConfig, out: Path, work: EyeWork | None = None) -> Summary:
    """Collect the scree weights per method and seed; write the CSV, figure and table."""
    from smembed.embedding.figures import save_figure, scree_figure

    work = EyeWork(config) if work is None else work
    stacked = _collect(config, work)
    methods = list(stacked)
    mean = {m: v.mean(axis=0) for m, v in stacked.items()}
    sd = {
        m: (v.std(axis=0, ddof=1) if len(v) > 1 else np.zeros(N_COMPONENTS))
        for m, v in stacked.items()
    }
    write_csv(
        out / "scree.csv",
        [
            {
                "method": m,
                "component": k + 1,
                "weight_mean": float(mean[m][k]),
                "weight_sd": float(sd[m][k]),
                "n_seeds": len(stacked[m]),
                "by_construction": _by_construction(m),
            }
            for m in methods
            for k in range(N_COMPONENTS)
        ],
    )
    fig = scree_figure(
        mean,
        title=f"RovingEye-v0 on {work.world}: scree, mean over {config.seeds} seed(s) "
        f"({work.budget.n_starts} starts)",
    )
    save_figure(fig, out / "scree.png", palette=True)
    beyond = {m: 1.0 - stacked[m][:, :POSE_DIMENSION].sum(axis=1) for m in methods}
    table = markdown_table(
        ["method", "weight 1", "weight 2", "weight 3", "weights 3-10"],
        [
            [
                m + (" — *by construction*" if _by_construction(m) else ""),
                float(mean[m][0]),
                float(mean[m][1]),
                float(mean[m][2]),
                float(beyond[m].mean()),
            ]
            for m in methods
        ],
    )
    return Summary(
        title=f"Figure 3: scree plot, RovingEye-v0 on {work.world}",
        claim=CLAIM,
        verdict=_verdict(beyond, config.seeds),
        tables=[table],
        figures=["scree.png"],
        notes=[
            "Normalised weight: the positive part of each of the ten largest eigenvalues over "
            "their sum (`EmbeddingReport.weights`); ballistic: of the jumps' Gram matrix.",
            "The verdict's measure, fixed before the run: the weight outside the first two "
            "components, i.e. what the embedding spends beyond the poses' dimension; the claim "
            "holds when sensor MDS spends more there than every multi-step method, in the mean "
            "and seed by seed.",
            "*By construction*: a ballistic embedding is the 2-D jumps themselves, so its weight "
            "beyond two components is 0 for any jumps, good or bad; those rows are left out of "
            "the verdict.",
            f"Image: {work.world}; {work.budget.n_starts} evaluation starts per seed, the same "
            "as `table1`; `scree.csv` holds the mean and sd per component.",
        ],
    )


def _verdict(beyond: dict[str, np.ndarray], n_seeds: int) -> str:
    counted = [m for m in beyond if not _by_construction(m)]
    others = [m for m in counted if m != _eye.SENSOR_MDS]
    sensor = beyond[_eye.SENSOR_MDS]
    mean = {m: float(beyond[m].mean()) for m in counted}
    below = [m for m in others if mean[m] < mean[_eye.SENSOR_MDS]]
    seeds = int(np.sum(np.all([beyond[m] < sensor for m in others], axis=0)))
    held = len(below) == len(others)
    word = "Held" if held else ("Held partly" if below else "Did not hold")
    listing = ", ".join(f"{m} {mean[m]:.3f}" for m in others)
    above = [m for m in others if m not in below]
    return (
        f"{word}: sensor MDS spends {mean[_eye.SENSOR_MDS]:.3f} of its weight beyond the first "
        f"two components, more than {len(below)} of the {len(others)} multi-step methods "
        f"({listing}; more than all of them in {seeds}/{n_seeds} seeds)"
        + (f"; less than {', '.join(above)}" if above else "")
        + ". Ballistic rows (0 beyond two components for any jumps) are left out as true by "
        "construction."
    )
