"""Figure 1's run: LSPI per seed, measured at every iteration, and the reference lines."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import write_csv
from smembed.benchmarks.reproduce._grid import (
    carry_forward,
    make_env,
    resolve_layout,
    ties_experiment,
)
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.reproduce.figure1.analysis import _summary

QUANTITIES = (
    "procrustes_error", "coverage", "error_reached", "aliased_share", "graded_error",
    "optimality", "success_rate", "mean_length", "negative_share",
)  # fmt: skip


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Train LSPI per seed, measure every iteration, draw and summarise (the package docstring)."""
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.figure1.figures import _figure
    from smembed.benchmarks.train import TrainConfig, prepare
    from smembed.embedding.figures import save_figure

    n_samples = 4000 if config.quick else None  # None: lspi.yml's 20000
    n_starts = 30 if config.quick else None  # None: every free non-goal cell
    layout_name, rows_ = resolve_layout(config.layout or "open")
    rows: list[dict[str, Any]] = []
    refs: list[dict[str, Any]] = []
    histories: list[list[dict[str, Any]]] = []
    converged_at: list[int | None] = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in config.progress_bar(range(config.seeds), desc="figure1 (LSPI seeds)"):
            prepared = prepare(
                TrainConfig.quiet(
                    tmp, algo="lspi", env="GridWorld-v0", seed=seed, n_timesteps=n_samples,
                    env_kwargs={"layout": list(rows_)}, n_eval_starts=n_starts,
                )
            )  # fmt: skip
            result = prepared.train()
            history = result["history"]
            histories.append(history)
            converged_at.append(history[-1]["timesteps"] if prepared.model.converged else None)
            starts = prepared.embedding_callback.starts
            refs += _reference_rows(make_env(rows_), starts, seed)
    curves = {
        q: carry_forward([[np.nan if r[q] is None else r[q] for r in h] for h in histories])
        for q in QUANTITIES
    }
    # the ties experiment's own policies and starts (every free cell), as results/ties holds
    ties = ties_experiment(rows_, config.seeds, config.quick, None if n_starts is None else starts)
    measured = curves["procrustes_error"][1]
    iterations = np.arange(measured.shape[1])
    for seed in range(config.seeds):
        for it in iterations:
            row: dict[str, Any] = {"seed": seed, "iteration": int(it)}
            row.update({q: float(curves[q][0][seed, it]) for q in QUANTITIES})
            row["measured"] = bool(measured[seed, it])
            rows.append(row)
    write_csv(out / "figure1.csv", rows)
    means = _means(curves, iterations)
    write_csv(out / "figure1_mean.csv", means)
    write_csv(out / "figure1_references.csv", refs)
    save_figure(
        _figure(curves, iterations, refs, config.seeds, layout_name), out / "figure1.png",
        palette=True,
    )  # fmt: skip
    return _summary(curves, iterations, refs, converged_at, n_starts, config, layout_name, ties)


def _reference_rows(env: Any, starts: np.ndarray, seed: int) -> list[dict[str, Any]]:
    """Embodied Isomap's and the random walk's errors on the starts LSPI is measured on."""
    from smembed.embedding import evaluate_isomap, evaluate_random_walk

    return [
        {
            "method": name,
            "seed": seed,
            "procrustes_error": report.procrustes_error,
            "success_rate": report.success_rate,
            "n_points": report.n_points,
        }
        for name, report in (
            ("embodied Isomap 2-D", evaluate_isomap(env, starts, seed=seed)),
            ("random walk", evaluate_random_walk(env, starts, seed=seed)),
        )
    ]


def _means(curves: dict[str, Any], iterations: np.ndarray) -> list[dict[str, Any]]:
    out = []
    for it in iterations:
        row: dict[str, Any] = {"iteration": int(it)}
        for q in ("procrustes_error", "optimality", "success_rate"):
            v = curves[q][0][:, it]
            row[f"{q}_mean"] = float(v.mean())
            row[f"{q}_sd"] = float(v.std(ddof=1)) if v.size > 1 else 0.0
        row["n_seeds_measured"] = int(curves["procrustes_error"][1][:, it].sum())
        out.append(row)
    return out
