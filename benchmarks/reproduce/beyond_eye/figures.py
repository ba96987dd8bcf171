"""beyond-eye's figures: error and score over training, and the distances on the same policies."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.reproduce.beyond_eye.analysis import DISTANCES, POLICIES


def _curves_figure(rows: list[dict[str, Any]], spear: list[dict[str, Any]], out: Path) -> str:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    agents = list(dict.fromkeys(r["agent"] for r in rows))
    fig = Figure(figsize=(5.2 * len(agents), 7.2), dpi=DPI)
    fig.subplots_adjust(left=0.08, right=0.92, bottom=0.08, top=0.93, hspace=0.38, wspace=0.42)
    axes = np.asarray(fig.subplots(2, len(agents), squeeze=False))
    for j, agent in enumerate(agents):
        mine = [r for r in rows if r["agent"] == agent]
        seeds = sorted({r["seed"] for r in mine})
        top, bottom = axes[0, j], axes[1, j]
        twin = top.twinx()
        for s in seeds:
            sel = [r for r in mine if r["seed"] == s]
            _plot_seed((top, twin, bottom), sel, s, s == seeds[0], mine[0]["env"])
        pooled = next(x for x in spear if x["agent"] == agent and x["seed"] == "pooled")
        rho = "undefined" if pooled["spearman"] is None else f"{pooled['spearman']:.2f}"
        top.set_title(f"{agent} ({mine[0]['env']})", fontsize="medium")
        top.set_xlabel("timesteps")
        top.set_ylabel("Procrustes error", color="tab:red")
        top.set_ylim(-0.02, 1.02)
        twin.set_ylabel("mean score", color="tab:blue")
        lines = top.get_legend_handles_labels()
        more = twin.get_legend_handles_labels()
        top.legend(lines[0] + more[0], lines[1] + more[1], fontsize="x-small", loc="center right")
        bottom.set_xlabel("mean score")
        bottom.set_ylabel("Procrustes error")
        bottom.set_ylim(-0.02, 1.02)
        bottom.set_title(f"one point per checkpoint; Spearman (pooled) {rho}", fontsize="small")
        bottom.legend(fontsize="x-small", ncol=2)
    name = "beyond-eye.png"
    save_figure(fig, out / name, palette=True)
    return name


def _plot_seed(
    axes: tuple[Any, Any, Any], sel: list[dict[str, Any]], s: int, first: bool, env: str
) -> None:
    """Plot one seed's checkpoints: error and score over time (top, twin), error against score."""
    top, twin, bottom = axes
    t = [r["timesteps"] for r in sel]
    kw = {"alpha": 0.8, "lw": 1.0, "marker": "o", "ms": 2.5}
    top.plot(
        t,
        [r["procrustes_error"] for r in sel],
        color="tab:red",
        label="Procrustes error" if first else None,
        **kw,
    )
    reached = [np.nan if r["error_reached"] is None else r["error_reached"] for r in sel]
    if not np.all(np.isnan(reached)) and env == "RovingEye-v0":
        top.plot(
            t,
            reached,
            color="tab:orange",
            ls=":",
            alpha=0.8,
            lw=1.0,
            label="error, starts that reached the goal" if first else None,
        )
    twin.plot(
        t,
        [r["mean_score"] for r in sel],
        color="tab:blue",
        alpha=0.5,
        lw=1.0,
        label="mean score" if first else None,
    )
    bottom.scatter(
        [r["mean_score"] for r in sel],
        [r["procrustes_error"] for r in sel],
        s=12,
        alpha=0.8,
        label=f"seed {s}",
    )


def _distances_figure(rows: list[dict[str, Any]], out: Path) -> str:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    fig = Figure(figsize=(8, 4), dpi=DPI)
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.14, top=0.9)
    ax = fig.add_subplot()
    width = 0.8 / len(DISTANCES)
    x = np.arange(len(POLICIES))
    for k, distance in enumerate(DISTANCES):
        vals = [
            [r["procrustes_error"] for r in rows if r["policy"] == p and r["distance"] == distance]
            for p in POLICIES
        ]
        mean = [np.mean(v) for v in vals]
        sd = [np.std(v, ddof=1) if len(v) > 1 else 0.0 for v in vals]
        label = f"{distance} (the paper's)" if distance == "dtw" else distance
        ax.bar(
            x + (k - (len(DISTANCES) - 1) / 2) * width, mean, width, yerr=sd, capsize=3, label=label
        )
    ax.set_xticks(x, POLICIES, fontsize="small")
    ax.set_ylabel("Procrustes error (mean ± sd over seeds)")
    ax.set_title("RovingEye-v0: trajectory distances on the same policies", fontsize="medium")
    ax.legend(fontsize="small")
    name = "beyond-eye_distances.png"
    save_figure(fig, out / name, palette=True)
    return name
