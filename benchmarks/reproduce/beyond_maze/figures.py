"""beyond-maze's figure: the maze, the geodesic layout, the references' and learners' maps."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.reproduce._maze import Maze
from smembed.benchmarks.reproduce.beyond_maze.analysis import (
    ALGOS,
    COMPETENCE,
    ECHOES,
    REFERENCES,
    UNTRAINED,
    _label,
)
from smembed.embedding.figures import DPI


def _draw_maze(ax: Any, env: Any, ticks: bool = False) -> None:
    """Draw the maze's walls to scale (grey squares of the cell size) and the goal (a star)."""
    from matplotlib.patches import Rectangle

    task = env.unwrapped.env
    maze = task.env.unwrapped.maze
    s = task.scaling
    for r, c in np.argwhere(task.walls):
        x, y = maze.cell_rowcol_to_xy(np.array([r, c]))
        ax.add_patch(Rectangle((x - s / 2, y - s / 2), s, s, color="0.75", zorder=0))
    ax.plot(*task.goal, marker="*", color="gold", markersize=14, markeredgecolor="k", zorder=5)
    h, w = task.walls.shape
    ax.set_xlim(-w * s / 2, w * s / 2)
    ax.set_ylim(-h * s / 2, h * s / 2)
    ax.set_aspect("equal")
    if ticks:  # metres, so that the panel reads to scale
        ax.tick_params(labelsize=7)
    else:
        ax.set_xticks([])
        ax.set_yticks([])


def _figure(
    env: Any, maze: Maze, shown: dict[str, Any], geo: dict[str, Any], budgets: dict[str, int]
) -> Any:
    """Three rows: the maze, the geodesic layout and the references; the learners; the nulls.

    The bottom row holds each learner's untrained policy (its checkpoint 0) and the first pose
    echo, the null models, on the same starts.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from smembed.embedding import procrustes

    task = env.unwrapped.env
    h, w = task.walls.shape
    side = 3.0  # inches per panel, the maze's aspect kept
    fig, axes = plt.subplots(
        3, 4, figsize=(4 * side, 3 * side * max(0.6, h / w) + 1.0), dpi=DPI, squeeze=False
    )
    starts = next(iter(shown.values())).poses
    colour = geo["to_goal"]
    _draw_maze(axes[0, 0], env, ticks=True)
    axes[0, 0].scatter(*starts.T, c=colour, cmap="viridis", s=14, zorder=3)
    axes[0, 0].set_title(
        f"maze (m), {len(starts)} starts\ncolour: geodesic distance to goal", fontsize=9
    )
    fit = procrustes(starts, geo["layout"])
    _draw_maze(axes[0, 1], env)
    axes[0, 1].scatter(*np.asarray(fit.aligned).T, c=colour, cmap="viridis", s=14, zorder=3)
    axes[0, 1].set_title(f"geodesic layout (Isomap)\nerror vs positions {fit.error:.2f}")
    panels = [(axes[0, 2], "oracle"), (axes[0, 3], "random walk")]
    panels += [(axes[1, i], a) for i, a in enumerate(ALGOS)]
    panels += [(axes[2, i], a) for i, a in enumerate((*UNTRAINED, ECHOES[0]))]
    for ax, name in panels:
        if name in shown:
            _embedding_panel(ax, env, name, shown[name], colour, budgets)
        else:
            ax.set_axis_off()
    axes[1, 3].set_axis_off()
    axes[1, 3].text(
        0.0, 0.5,
        "Each embedding: DTW over the force\nsequences, 2-D classical MDS,\n"
        "aligned (Procrustes) on the true\npositions; error: the paper's.\n"
        "Grey: walls, to scale. Star: goal.\n"
        "Bottom row: the null models\n(untrained networks, a pose echo).",
        transform=axes[1, 3].transAxes, va="center", fontsize=8,
    )  # fmt: skip
    for ax in axes.flat:
        ax.title.set_fontsize(9)
    fig.suptitle(f"beyond-maze on {maze.label}, seed 0", fontsize=10)
    fig.tight_layout()
    return fig


def _embedding_panel(
    ax: Any, env: Any, name: str, report: Any, colour: Any, budgets: dict[str, int]
) -> None:
    """Draw one policy's embedding over the maze, titled with its error and success."""
    from smembed.embedding.figures import draw_embedding

    _draw_maze(ax, env)
    draw_embedding(ax, report.poses, report.aligned_points, colors=colour, sizes=(6, 14))
    legend = ax.get_legend()
    if legend is not None:
        legend.remove()
    head = f"{name.upper()} ({budgets[name]:,} steps)" if name in ALGOS else _label(name)
    if name not in REFERENCES and name not in ALGOS:
        head += " (null model)"
    title = f"{head}\nerror {report.procrustes_error:.2f}, success {report.success_rate:.0%}"
    if name in ALGOS and report.success_rate < COMPETENCE:
        title += f"\nnot competent (success < {COMPETENCE:.0%})"
        ax.set_title(title, color="firebrick")
    else:
        ax.set_title(title)
