"""Figure 1's figure: the error and the policy's quality against LSPI's iterations."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.reproduce._grid import band
from smembed.benchmarks.reproduce.figure1.analysis import _reference_means
from smembed.embedding.figures import DPI


def _figure(
    curves: dict[str, Any],
    iterations: np.ndarray,
    refs: list[dict[str, Any]],
    n_seeds: int,
    layout: str,
) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 6), dpi=DPI)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.09, top=0.91, hspace=0.12)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    band(top, iterations, curves["procrustes_error"][0], color="tab:red",
         label="sensorimotor embedding (DTW, 2-D)")  # fmt: skip
    styles = {"embodied Isomap 2-D": "tab:blue", "random walk": "0.4"}
    for name, value in _reference_means(refs).items():
        top.axhline(value, color=styles.get(name, "k"), ls="--", lw=1.2,
                    label=f"{name} ({value:.3f})")  # fmt: skip
    top.set_ylabel("Procrustes error")
    top.set_ylim(0, 1.05)
    top.legend(fontsize="small", loc="center left")
    band(bottom, iterations, curves["optimality"][0], color="tab:green",
         label="optimality (SPL)")  # fmt: skip
    band(bottom, iterations, curves["success_rate"][0], color="tab:purple",
         label="share of starts reaching the goal")  # fmt: skip
    bottom.set_ylabel("policy quality")
    bottom.set_xlabel("LSPI policy iteration")
    bottom.set_ylim(-0.03, 1.05)
    bottom.legend(fontsize="small", loc="lower right")
    from matplotlib.ticker import MaxNLocator

    bottom.xaxis.set_major_locator(MaxNLocator(integer=True))
    fig.suptitle(
        f"Figure 1: LSPI on GridWorld-v0 ({layout}), mean ± 1 sd over {n_seeds} seed(s)",
        fontsize="medium",
    )
    return fig
