"""The scree's analysis: the claim, the weight beyond the poses' dimension, the verdict."""

from __future__ import annotations

import numpy as np

from smembed.benchmarks.common.tables import markdown_table
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import Summary, held_phrase

CLAIM = (
    "A compact representation (ballistic trajectories) has a small number of high-weight "
    "components; MDS on sensor distances has a less concentrated weight distribution."
)
#: The verdict's measure, fixed before any run: the weight beyond the poses' dimension.
POSE_DIMENSION = 2


def _by_construction(method: str) -> bool:
    return "ballistic" in method


def _verdict(beyond: dict[str, np.ndarray], n_seeds: int) -> str:
    counted = [m for m in beyond if not _by_construction(m)]
    others = [m for m in counted if m != _eye.SENSOR_MDS]
    sensor = beyond[_eye.SENSOR_MDS]
    mean = {m: float(beyond[m].mean()) for m in counted}
    below = [m for m in others if mean[m] < mean[_eye.SENSOR_MDS]]
    seeds = int(np.sum(np.all([beyond[m] < sensor for m in others], axis=0)))
    word = held_phrase(
        len(below), len(others), every="Held", some="Held partly", none="Did not hold"
    )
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


def _summary(
    stacked: dict[str, np.ndarray], mean: dict[str, np.ndarray], work: EyeWork, n_seeds: int
) -> Summary:
    """Tabulate the weights per method; judge on the weight beyond the poses' dimension."""
    methods = list(stacked)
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
        verdict=_verdict(beyond, n_seeds),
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
