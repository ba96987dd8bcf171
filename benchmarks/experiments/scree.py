"""``scree``: normalised weight of the first ten components (the paper's Figure 3).

Ballistic (fit on the evaluation starts: the paper's), the hand-coded oracle and MDS on sensor
distances, on the same evaluation starts as ``table1``, mean over seeds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smembed.benchmarks.experiments import _eye
from smembed.benchmarks.reproduce import ReproduceConfig, Summary, markdown_table, write_csv

CLAIM = (
    "A compact representation (ballistic trajectories) has a small number of high-weight "
    "components; MDS on sensor distances has a less concentrated weight distribution."
)
METHODS = (_eye.BALLISTIC_FIT, _eye.HAND_CODED, _eye.SENSOR_MDS)
N_COMPONENTS = 10


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Collect the scree weights per method and seed; write the CSV, figure and table."""
    from smembed.embedding.figures import save_figure, scree_figure

    b = _eye.budget(config)
    weights: dict[str, list[np.ndarray]] = {m: [] for m in METHODS}
    for seed in config.progress_bar(range(config.seeds), desc="scree"):
        reports = _eye.method_reports(seed, b)
        for m in METHODS:
            w = np.zeros(N_COMPONENTS)
            got = np.asarray(reports[m].weights[:N_COMPONENTS], dtype=float)
            w[: got.size] = got
            weights[m].append(w)
    stacked = {m: np.stack(v) for m, v in weights.items()}
    mean = {m: v.mean(axis=0) for m, v in stacked.items()}
    sd = {
        m: (v.std(axis=0, ddof=1) if len(v) > 1 else np.zeros(N_COMPONENTS))
        for m, v in stacked.items()
    }
    rows = [
        {
            "method": m,
            "component": k + 1,
            "weight_mean": float(mean[m][k]),
            "weight_sd": float(sd[m][k]),
            "n_seeds": len(stacked[m]),
        }
        for m in METHODS
        for k in range(N_COMPONENTS)
    ]
    write_csv(out / "scree.csv", rows)
    fig = scree_figure(
        mean, title=f"RovingEye-v0: scree, mean over {config.seeds} seed(s) ({b.n_starts} starts)"
    )
    save_figure(fig, out / "scree.png", palette=True)

    # The poses are 2-D: a compact embedding puts its weight in the first two components.
    beyond = {m: float(1.0 - stacked[m][:, :2].sum(axis=1).mean()) for m in METHODS}
    per_seed = {m: 1.0 - stacked[m][:, :2].sum(axis=1) for m in METHODS}
    ordered = beyond[_eye.BALLISTIC_FIT] < beyond[_eye.HAND_CODED] < beyond[_eye.SENSOR_MDS]
    n_ordered = int(
        np.sum(
            (per_seed[_eye.BALLISTIC_FIT] < per_seed[_eye.HAND_CODED])
            & (per_seed[_eye.HAND_CODED] < per_seed[_eye.SENSOR_MDS])
        )
    )
    verdict = (
        f"{'Held' if ordered else 'Did not hold'}: weight beyond the first two components "
        f"(the poses' dimension) is {beyond[_eye.BALLISTIC_FIT]:.3f} for ballistic, "
        f"{beyond[_eye.HAND_CODED]:.3f} for hand-coded and {beyond[_eye.SENSOR_MDS]:.3f} for "
        f"sensor MDS (that order in {n_ordered}/{config.seeds} seeds); sensor MDS puts "
        f"{mean[_eye.SENSOR_MDS][0]:.3f} of its weight on the first component alone "
        f"(hand-coded {mean[_eye.HAND_CODED][0]:.3f}, ballistic {mean[_eye.BALLISTIC_FIT][0]:.3f})."
    )
    table = markdown_table(
        ["method", "weight 1", "weight 2", "weight 3", "weights 3-10"],
        [[m, float(mean[m][0]), float(mean[m][1]), float(mean[m][2]), beyond[m]] for m in METHODS],
    )
    return Summary(
        title="Figure 3: scree plot, RovingEye-v0",
        claim=CLAIM,
        verdict=verdict,
        tables=[table],
        figures=["scree.png"],
        notes=[
            "Normalised weight: the positive part of each of the ten largest eigenvalues over "
            "their sum (`EmbeddingReport.weights`); ballistic: of the jumps' Gram matrix (2-D "
            "points, so components 3-10 are 0).",
            "The verdict's measure, fixed before the run: the weight outside the first two "
            "components, i.e. what the embedding spends beyond the poses' dimension.",
            f"{b.n_starts} evaluation starts per seed, the same as `table1`; `scree.csv` holds "
            "the mean and sd per component.",
        ],
    )
