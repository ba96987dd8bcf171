"""beyond-grid's figures: error and quality over training; the distances on the same policies."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.reproduce._grid import band
from smembed.benchmarks.reproduce.beyond_grid.analysis import ALGOS, DISTANCE_NAMES, _distance_table
from smembed.embedding.figures import DPI

COLORS = {"dqn": "tab:orange", "ppo": "tab:blue"}


def _curves(checkpoints: list[dict[str, Any]], algo: str, n_seeds: int) -> dict[str, Any]:
    per_seed = [
        [r for r in checkpoints if r["algo"] == algo and r["seed"] == s] for s in range(n_seeds)
    ]
    length = min(len(h) for h in per_seed)  # every seed has the same checkpoint steps
    return {
        "timesteps": np.array([r["timesteps"] for r in per_seed[0][:length]]),
        **{
            q: np.array([[r[q] for r in h[:length]] for h in per_seed], dtype=float)
            for q in ("procrustes_error", "optimality")
        },
    }


def _training_figure(checkpoints: list[dict[str, Any]], n_seeds: int, layout: str) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 4), dpi=DPI)
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.13, top=0.85, wspace=0.42)
    axes = fig.subplots(1, len(ALGOS) + 1)
    for ax, algo in zip(axes, ALGOS, strict=False):
        c = _curves(checkpoints, algo, n_seeds)
        band(ax, c["timesteps"], c["procrustes_error"], color="tab:red", label="Procrustes error")
        ax.set_ylabel("Procrustes error", color="tab:red")
        ax.set_ylim(-0.03, 1.05)
        twin = ax.twinx()
        band(twin, c["timesteps"], c["optimality"], color="tab:green", label="optimality (SPL)")
        twin.set_ylabel("optimality (SPL)", color="tab:green")
        twin.set_ylim(-0.03, 1.05)
        ax.set_xlabel("timesteps")
        ax.set_title(f"{algo.upper()}: mean ± 1 sd over {n_seeds} seed(s)", fontsize="medium")
    scatter = axes[-1]
    for algo in ALGOS:
        mine = [r for r in checkpoints if r["algo"] == algo]
        scatter.scatter(
            [r["optimality"] for r in mine], [r["procrustes_error"] for r in mine],
            s=14, alpha=0.7, color=COLORS[algo], label=algo.upper(),
        )  # fmt: skip
    scatter.set_xlabel("optimality (SPL)")
    scatter.set_ylabel("Procrustes error")
    scatter.set_xlim(-0.03, 1.05)
    scatter.set_ylim(0, 1.05)
    scatter.set_title("every checkpoint of every seed", fontsize="medium")
    scatter.legend(fontsize="small")
    fig.suptitle(
        f"Beyond the paper: SB3 agents on GridWorld-v0 ({layout}), sensorimotor embedding "
        "(DTW, 2-D) at each checkpoint",
        fontsize="medium",
    )
    return fig


def _distance_figure(distances: list[dict[str, Any]], n_seeds: int) -> Any:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import grouped_bars

    table = _distance_table(distances)
    policies = list(table)
    fig = Figure(figsize=(10, 4), dpi=DPI)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.2, top=0.88)
    ax = fig.add_subplot()
    grouped_bars(ax, policies, {d: [table[p][d] for p in policies] for d in DISTANCE_NAMES})
    ax.set_xticks(ax.get_xticks(), policies, rotation=20, ha="right", fontsize="small")
    ax.set_ylabel("Procrustes error")
    ax.set_ylim(0, 1.05)
    ax.legend(title="trajectory distance", fontsize="small")
    ax.set_title(
        f"Trajectory distances on the same policies (mean ± 1 sd over {n_seeds} seed(s))",
        fontsize="medium",
    )
    return fig
