"""Figure 6's figure: the ground truth beside each panel's embedding of seed 0's starts."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.figure6.analysis import PANELS, _label


def _figure(work: EyeWork, shown: dict[str, Any], poses: np.ndarray, path: Path) -> None:
    """Draw the ground truth beside every panel's embedding of seed 0's starts."""
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    eye, _ = work.make_envs()
    goal = eye.unwrapped.goal
    colors = _eye.pose_colors(poses)
    fig = Figure(figsize=(13, 3.9), dpi=DPI)
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.14, top=0.86, wspace=0.3)
    axes = fig.subplots(1, 1 + len(PANELS))
    _eye.draw_embedding(
        axes[0], poses, None, goal, title=f"ground truth ({len(poses)} starts)", colors=colors
    )
    for ax, m in zip(axes[1:], PANELS, strict=True):
        r = shown[m]
        _eye.draw_embedding(
            ax,
            poses,
            r.aligned_points,
            goal,
            colors=colors,
            title=f"{_label(m)}\nProcrustes error {r.procrustes_error:.3f}",
        )
    axes[1].legend(loc="lower left", fontsize="x-small", framealpha=0.8)
    fig.suptitle(
        f"RovingEye-v0 on {work.world}, seed 0: embeddings aligned on the true poses "
        "(star: the goal)",
        fontsize="medium",
    )
    save_figure(fig, path, palette=True)
