"""Table I's figure: the Procrustes error against the mean score, per method."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def _figure(agg: list[dict[str, Any]], out: Path, world: str) -> str:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    fig = Figure(figsize=(7.5, 4.8), dpi=DPI)
    fig.subplots_adjust(left=0.1, right=0.66, bottom=0.12, top=0.92)
    ax = fig.add_subplot()
    markers = {"paper": "o", "extra": "D", "SB3": "s", "by construction": "x"}
    colors = iter(f"C{i}" for i in range(10))
    for a in agg:
        color = next(colors)
        err, err_sd = a["procrustes_error_mean"], a["procrustes_error_sd"] or 0.0
        if a["mean_score_mean"] is None:  # sensor MDS: no policy, no score
            ax.axhline(err, color=color, ls="--", lw=1.2, label=f"{a['method']} (no score)")
            continue
        ax.errorbar(
            a["mean_score_mean"],
            err,
            xerr=a["mean_score_sd"] or 0.0,
            yerr=err_sd,
            fmt=markers[a["group"]],
            color=color,
            ms=7,
            capsize=3,
            label=a["method"] + (" (by construction)" if a["group"] == "by construction" else ""),
        )
    ax.set_xlabel("mean trajectory score (0.9^(moves - 1) x final reward)")
    ax.set_ylabel("Procrustes error")
    ax.set_ylim(bottom=-0.02)
    ax.set_xlim(right=max(1.03, ax.get_xlim()[1]))
    ax.set_title(f"RovingEye-v0 on {world}, mean ± sd over seeds", fontsize="medium")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small", frameon=False)
    name = "table1.png"
    save_figure(fig, out / name, palette=True)
    return name
