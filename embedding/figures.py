"""Figures a person would rather look at than read: embedding vs truth, scree, error vs quality.

Every ``*_figure`` function returns a :class:`matplotlib.figure.Figure` built without pyplot (no
global state, no display needed), and every ``draw_*``/``grouped_bars`` draws on an axis the
caller made; :func:`save_figure` writes a figure as a PNG. SB3's logger turns the same
figures into TensorBoard images.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

#: Resolution of every figure: enough for TensorBoard and the README, cheap to rasterise.
DPI = 80


def draw_embedding(
    ax: Any,
    poses: npt.ArrayLike,
    aligned: npt.ArrayLike,
    *,
    columns: tuple[int, int] = (0, 1),
    colors: Any = "tab:red",
    sizes: tuple[float, float] = (14, 14),
    labels: tuple[str, str] = ("ground truth", "embedding"),
) -> None:
    """Draw the aligned points over the true poses on ``ax``, with a segment from each to its pose.

    The one drawing of an embedding against the ground truth (the paper's Figure 6):
    :func:`embedding_figure` and the experiments' panels add their world (walls, image, goal)
    around it.

    Parameters
    ----------
    ax : matplotlib Axes
    poses : array-like of shape (n, >=2)
        Ground-truth poses.
    aligned : array-like of shape (n, >=2)
        Embedded points after Procrustes alignment, in the poses' frame.
    columns : (int, int), default=(0, 1)
        The pose coordinates drawn as x and y (``(1, 0)`` for GridWorld's ``(row, col)``).
    colors : colour or array-like of shape (n, ...), default="tab:red"
        Of the embedded points (one per point lets a start be followed across panels).
    sizes : (float, float), default=(14, 14)
        Marker sizes of the poses and of the points.
    labels : (str, str)
        Legend labels of the poses and of the points.
    """
    cols = list(columns)
    p = np.asarray(poses, dtype=float)[:, cols]
    q = np.asarray(aligned, dtype=float)[:, cols]
    if p.shape != q.shape:
        raise ValueError(f"poses and aligned must have the same shape; got {p.shape}, {q.shape}.")
    ax.add_collection(LineCollection(list(np.stack([p, q], axis=1)), colors="0.6", linewidths=0.7))
    ax.scatter(p[:, 0], p[:, 1], s=sizes[0], c="black", label=labels[0], zorder=3)
    ax.scatter(q[:, 0], q[:, 1], s=sizes[1], c=colors, label=labels[1], zorder=4)


def embedding_figure(
    poses: npt.ArrayLike,
    aligned: npt.ArrayLike,
    *,
    title: str | None = None,
    labels: tuple[str, str] = ("ground truth", "embedding"),
    axis_names: tuple[str, str] = ("pose[0]", "pose[1]"),
) -> Figure:
    """Embedded points aligned on the ground truth, each linked to its true pose (paper, Fig. 6).

    Parameters
    ----------
    poses : array-like of shape (n, 2)
        Ground-truth poses.
    aligned : array-like of shape (n, >=2)
        Embedded points after Procrustes alignment, in the poses' frame (extra columns ignored).
    """
    fig = Figure(figsize=(5, 5), dpi=DPI)
    fig.subplots_adjust(left=0.14, right=0.97, bottom=0.11, top=0.93)
    ax = fig.add_subplot()
    draw_embedding(ax, poses, aligned, labels=labels)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(axis_names[0])
    ax.set_ylabel(axis_names[1])
    ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title, fontsize="medium")
    return fig


def grouped_bars(
    ax: Any,
    groups: Sequence[str],
    series: Mapping[str, Sequence[Sequence[float]]],
    *,
    labels: Mapping[str, str] | None = None,
) -> None:
    """Draw one bar per (group, series): the mean of its values, with a 1-sd error bar.

    The one grouped-bar chart of the experiments (e.g. the Procrustes error of each trajectory
    distance, grouped by policy).

    Parameters
    ----------
    ax : matplotlib Axes
    groups : sequence of str
        The x tick labels.
    series : mapping of str to sequences
        ``series[name][i]``: the values (e.g. one per seed) of series ``name`` in group ``i``;
        one value gets no error bar.
    labels : mapping of str to str, optional
        Legend label per series (default: its name).
    """
    width = 0.8 / max(len(series), 1)
    x = np.arange(len(groups))
    for k, (name, per_group) in enumerate(series.items()):
        values = [np.asarray(v, dtype=float) for v in per_group]
        mean = [v.mean() for v in values]
        sd = [v.std(ddof=1) if v.size > 1 else 0.0 for v in values]
        offset = (k - (len(series) - 1) / 2) * width
        label = (labels or {}).get(name, name)
        ax.bar(x + offset, mean, width, yerr=sd, capsize=2, label=label)
    ax.set_xticks(x, list(groups), fontsize="small")


def scree_figure(weights: Mapping[str, npt.ArrayLike], *, title: str | None = None) -> Figure:
    """Normalised weight of the first components, one line per method (paper, Fig. 3)."""
    fig = Figure(figsize=(5, 3.5), dpi=DPI)
    fig.subplots_adjust(left=0.14, right=0.97, bottom=0.15, top=0.9)
    ax = fig.add_subplot()
    for name, w in weights.items():
        w = np.asarray(w, dtype=float)
        ax.plot(np.arange(1, len(w) + 1), w, marker="o", ms=4, label=name)
    ax.set_xlabel("component")
    ax.set_ylabel("normalised weight")
    ax.set_ylim(bottom=0)
    ax.xaxis.set_major_locator(_integer_locator())
    if len(weights) > 1:
        ax.legend(fontsize="small")
    if title:
        ax.set_title(title, fontsize="medium")
    return fig


def error_quality_figure(
    steps: Sequence[float],
    errors: Sequence[float],
    quality: Sequence[float],
    *,
    quality_name: str = "policy quality",
    step_name: str = "timesteps",
    title: str | None = None,
    graded: Sequence[float] | None = None,
    coverage: Sequence[float] | None = None,
) -> Figure:
    """Draw the errors, coverage and quality over checkpoints, and the errors against quality.

    Left: the paper's (Procrustes) error and, when given, the graded error against ``steps``
    (left axis), quality and coverage (the share of starts that reached the goal) on a second
    axis. Right: each error against quality, one point per checkpoint, coloured from first
    (light) to last (dark): the paper's claim is that the points fall from left to right.
    """
    s, e, q = (np.asarray(v, dtype=float) for v in (steps, errors, quality))
    g = None if graded is None else np.asarray(graded, dtype=float)
    c = None if coverage is None else np.asarray(coverage, dtype=float)
    sizes = [v.size for v in (s, e, q, g, c) if v is not None]
    if len(set(sizes)) > 1:
        raise ValueError(
            "steps, errors, quality (and graded, coverage when given) must have the same "
            f"length; got {', '.join(map(str, sizes))}."
        )
    fig = Figure(figsize=(10, 4.2), dpi=DPI)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.27, top=0.86, wspace=0.5)
    left, right = fig.subplots(1, 2)
    left.plot(s, e, marker="o", ms=4, color="tab:red", label="paper's error")
    if g is not None:
        left.plot(s, g, marker="^", ms=4, color="tab:purple", ls="--", label="graded error")
    left.set_xlabel(step_name)
    left.set_ylabel("error (0 = exact)")
    twin = left.twinx()
    twin.plot(s, q, marker="s", ms=3, color="tab:blue", label=quality_name)
    if c is not None:
        twin.plot(s, c, marker="d", ms=3, color="tab:green", ls=":", label="coverage")
    twin.set_ylabel(f"{quality_name}, coverage")
    twin.set_ylim(-0.05, 1.05)
    order = np.linspace(0.25, 1.0, max(len(s), 1))
    for err, cmap, marker in ((e, "Reds", "o"), (g, "Purples", "^")):
        if err is not None:
            right.plot(q, err, color="0.8", zorder=1)
            right.scatter(q, err, c=order, cmap=cmap, vmin=0, vmax=1, edgecolors="k",
                          marker=marker, zorder=2)  # fmt: skip
    right.set_xlabel(quality_name)
    right.set_ylabel("error (0 = exact)")
    handles = [*left.get_legend_handles_labels()[0], *twin.get_legend_handles_labels()[0]]
    fig.legend(handles=handles, loc="lower center", ncols=len(handles), frameon=False)
    fig.suptitle(title or f"Errors and coverage against {quality_name}")
    return fig


def render_rgb(fig: Figure) -> npt.NDArray[np.uint8]:
    """Draw ``fig`` once with Agg and return its pixels, shape (height, width, 3)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def save_figure(
    fig: Figure | npt.NDArray[np.uint8], path: str | Path, *, palette: bool = False
) -> Path:
    """Write a figure (or pixels from :func:`render_rgb`) as a PNG, creating folders.

    ``palette=True`` writes a 256-colour PNG (Pillow's median cut, Pillow being matplotlib's
    own dependency): the plots' few colours and their anti-aliased blends fit, and the file is
    about a third of the RGB one's size, which matters for figures committed to a repository.
    """
    import cv2

    rgb = render_rgb(fig) if isinstance(fig, Figure) else fig
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # a whole PNG or none: written beside it, then moved over it (a full disk leaves no part)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        if palette:
            from PIL import Image

            Image.fromarray(np.ascontiguousarray(rgb)).quantize(256).save(tmp, optimize=True)
        else:  # encoded in memory, written by Python: a refused write says why (no libpng error)
            ok, png = cv2.imencode(path.suffix or ".png", np.ascontiguousarray(rgb[..., ::-1]))
            if not ok:
                raise OSError(errno.EINVAL, "OpenCV could not encode the image", str(path))
            tmp.write_bytes(png.tobytes())
        os.replace(tmp, path)
    except OSError as e:
        if e.filename is None or str(e.filename) == str(tmp):
            raise OSError(e.errno, e.strerror or str(e), str(path)) from e
        raise
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _integer_locator() -> Any:
    from matplotlib.ticker import MaxNLocator

    return MaxNLocator(integer=True)
