"""Figure 2's figure: each layout's embeddings, one row per method."""

from __future__ import annotations

from typing import Any

from smembed.benchmarks.reproduce._grid import draw_embedding
from smembed.benchmarks.reproduce.figure2.analysis import METHODS
from smembed.embedding.figures import DPI


def _figure(shown: dict[tuple[str, str], Any], layouts: dict[str, tuple[str, ...]]) -> Any:
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(name for name, _ in shown))
    fig = Figure(figsize=(2.3 * len(names), 2.5 * len(METHODS) + 0.6), dpi=DPI)
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.07, top=0.9, wspace=0.25, hspace=0.35)
    axes = fig.subplots(len(METHODS), len(names), squeeze=False)
    for j, name in enumerate(names):
        for i, method in enumerate(METHODS):
            report = shown[name, method]
            draw_embedding(
                axes[i, j],
                layouts[name],
                report.poses,
                report.aligned_points,
                title=f"{name}\n{method}: error {report.procrustes_error:.3f}",
            )
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize="small", frameon=False)
    fig.suptitle(
        "Figure 2: embeddings of an optimal LSPI policy (seed 0) aligned on the true cells "
        "(Procrustes); walls grey, goal green; 3-D Isomap drawn in the floor plane",
        fontsize="medium",
    )
    return fig
