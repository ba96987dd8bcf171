"""The ties experiment's figure: the distributions of the error per layout."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.embedding.figures import DPI


def _figure(rows: list[dict[str, Any]]) -> Any:
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(r["layout"] for r in rows))
    fig = Figure(figsize=(1.3 * len(names) + 2, 4), dpi=DPI)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.25, top=0.88)
    ax = fig.add_subplot()
    for k, (key, color) in enumerate((("procrustes_error", "tab:red"),
                                      ("graded_error", "tab:blue"))):  # fmt: skip
        data = [[r[key] for r in rows if r["layout"] == n] for n in names]
        pos = np.arange(len(names)) + (k - 0.5) * 0.35
        parts = ax.boxplot(data, positions=pos, widths=0.3, patch_artist=True, showfliers=True)
        for box in parts["boxes"]:
            box.set_facecolor(color)
            box.set_alpha(0.5)
        ax.plot([], [], color=color, lw=6, alpha=0.5,
                label="paper's DTW" if k == 0 else "graded distance")  # fmt: skip
    ax.set_xticks(np.arange(len(names)), names, rotation=25, ha="right", fontsize="small")
    ax.set_ylabel("Procrustes error")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize="small")
    ax.set_title("Optimal policies (SPL 1) with random tie-breaks", fontsize="medium")
    return fig
