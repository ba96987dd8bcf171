"""The competence-format report's figures: iqm, profiles, heatmap, steps.

Each reads an aggregated :class:`~smembed.benchmarks.suite.leaderboard.metrics.Board` and
writes one PNG into the run folder: ``iqm.png``, ``profiles.png``, ``heatmap.png`` and
``steps.png``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import BAND, ORACLE, RANDOM, REFERENCES
from smembed.benchmarks.suite.leaderboard.metrics import (
    QUALITY_NAMES,
    Board,
    _finite,
    _iqm,
    _kinds,
)
from smembed.benchmarks.suite.scores import MIN_RUNS

#: Thresholds of the performance profiles.
TAUS = np.linspace(-0.25, 1.05, 53)
#: The x label of a geometry panel: the scale.
GEOMETRY_AXIS = "IQM geometry, 95 % CI\n(0 = random walk, 1 = perfect recovery)"


def _no_bar(board: Board, algo: str, geometry: bool) -> str:
    """Why a learner has no bar in a panel of ``iqm.png``."""
    if not geometry:  # a quality panel: no done run on the worlds of that quality
        return "not run on these worlds"
    if board.rows[algo]["n"]:
        return "not ranked (too few runs)"
    return (
        "failed (see the leaderboard)" if algo in board.failed else "not run (skipped everywhere)"
    )


def iqm_figure(board: Board) -> Any:
    """IQM with 95 % intervals per measure and per quality kind, the band as a grey span."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    from smembed.embedding.figures import DPI

    ms, kinds = board.measures, _kinds(board)
    order = sorted(board.learners, key=lambda a: -_finite(board.rows[a][ms[0]][0]))
    names = [*order, *(r for r in (RANDOM, ORACLE, BAND) if r in board.rows)]
    panels = [(m, f"geometry at competence\n({m})", GEOMETRY_AXIS) for m in ms]
    panels += [(f"quality_{k}", f"quality: {QUALITY_NAMES.get(k, k)}",
                f"IQM {QUALITY_NAMES.get(k, k)}, 95 % CI") for k in kinds]  # fmt: skip
    fig = Figure(figsize=(4.4 * len(panels) + 2.0, 0.45 * len(names) + 2.6), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(1, len(panels), sharey=True))
    for ax, (key, title, label) in zip(axes, panels, strict=True):
        values = [board.rows[a][key] for a in names]
        ends = [v for t in values for v in t if math.isfinite(v)]
        lo_x, hi_x = min([0.0, *ends]), max([1.0, *ends])
        pad = 0.06 * (hi_x - lo_x)
        ax.set_xlim(lo_x - pad, hi_x + pad)  # every bar inside the axes
        if key in ms and BAND in board.rows:
            _, blo, bhi = board.rows[BAND][key]
            if math.isfinite(blo):
                ax.axvspan(blo, bhi, color="0.5", alpha=0.18, lw=0)
        for y, (a, (p, lo, hi)) in enumerate(zip(names, values, strict=True)):
            if not math.isfinite(p):
                ax.text(lo_x, y, f" {_no_bar(board, a, key in ms)}", va="center")
                continue
            color = "0.55" if a in REFERENCES else "tab:blue"
            ax.barh(y, max(hi - lo, 1e-3), left=lo, height=0.6, color=color, alpha=0.55)
            ax.plot([p, p], [y - 0.3, y + 0.3], color="k")
        ax.set_yticks(range(len(names)), [_short(a, board) for a in names])
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.set_title(title)
        ax.set_xlabel(label)
    axes[0].invert_yaxis()
    layout(fig, f"{board.suite.tag}: IQM over competent runs (95 % CI); grey span: "
           "optimal-policy band (5-95 %)")  # fmt: skip
    return fig


def _iqm_figure(folder: Path, board: Board) -> Path:
    return save(iqm_figure(board), folder / "iqm.png")


def _short(a: str, board: Board) -> str:
    if a == BAND:
        return "optimal (band)"
    if a in REFERENCES:
        return a
    return a if board.rows[a]["ranked"] else f"{a} (not ranked)"


def profiles_figure(board: Board) -> Any:
    """Draw performance profiles, one panel per learner (the others thin and grey behind it).

    One panel each, rather than every band over the others: seven overlapping bands could not
    be told apart. The optimal-policy band's profile is dashed in every panel.
    """
    from matplotlib.figure import Figure

    from smembed.benchmarks.suite.stats import performance_profile
    from smembed.embedding.figures import DPI

    m = board.measures[0]
    profiles = {a: performance_profile(board.tasks(a, m, board.ranked(a)), TAUS, reps=300)
                for a in board.learners if board.ranked(a)}  # fmt: skip
    band = [np.concatenate([np.array(v) for v in board.band[e][m].values()]) for e in board.band]
    optimal = performance_profile(band, TAUS, reps=300) if band else None
    cols = min(4, max(len(profiles), 1))
    rows = max(math.ceil(len(profiles) / cols), 1)
    fig = Figure(figsize=(3.9 * cols + 0.6, 3.3 * rows + 1.2), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, (a, (prof, lo, hi)) in zip(axes, profiles.items(), strict=False):
        for other, (p2, _, _) in profiles.items():
            if other != a:
                ax.plot(TAUS, p2, color="0.75", lw=1)
        if optimal is not None:
            ax.plot(TAUS, optimal[0], color="0.3", ls="--", label="optimal-policy band")
        ax.plot(TAUS, prof, color="tab:blue", lw=2, label=a)
        ax.fill_between(TAUS, lo, hi, color="tab:blue", alpha=0.2, lw=0)
        ax.set_title(f"{a} ({len(board.ranked(a))} exp.)")
        ax.set_xlabel(rf"geometry $\tau$ ({m})" + "\n(0 = random walk, 1 = perfect)")
        ax.set_ylabel(r"runs with score $> \tau$")
    if not profiles:
        say(axes[0], "no learner ranked (too few competent runs)")
    for ax in axes[max(len(profiles), 1) :]:
        ax.set_visible(False)
    layout(fig, f"{board.suite.tag}: performance profiles at competence, 95 % bands (grey: "
           "the other learners; dashed: optimal-policy band)")  # fmt: skip
    return fig


def _profiles_figure(folder: Path, board: Board) -> Path:
    return save(profiles_figure(board), folder / "profiles.png")


def heatmap_figure(board: Board) -> Any:
    """Geometry at competence per learner and experiment, unranked cells grey and labelled."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch, Rectangle

    from smembed.embedding.figures import DPI

    m, exps = board.measures[0], board.experiments
    names = [*board.learners, *([BAND] if board.band else [])]
    grid = np.full((len(names), len(exps)), np.nan)
    text = [["" for _ in exps] for _ in names]
    for i, a in enumerate(names):
        for j, e in enumerate(exps):
            if a == BAND:
                v = [x for d in board.band.get(e, {}).get(m, {}).values() for x in d]
                if v:
                    grid[i, j] = float(np.median(v))
                    text[i][j] = f"{grid[i, j]:.2f}\nmedian"
                continue
            c = board.cell(a, e)
            if c.ranked:
                grid[i, j] = _iqm(c.scores[m])
                text[i][j] = f"{grid[i, j]:.2f}\n{c.rate()}"
            elif (a, e) in board.skipped and not c.n:
                text[i][j] = "skipped"
            elif c.n:
                text[i][j] = f"too few\n{c.rate()}"
            else:
                text[i][j] = "not run"
    fig = Figure(figsize=(1.5 * len(exps) + 4.0, 0.72 * len(names) + 3.2), dpi=DPI)
    ax = fig.subplots()
    im = ax.imshow(np.ma.masked_invalid(grid), cmap="viridis", vmin=0, vmax=1, aspect="auto")
    for i in range(len(names)):
        for j in range(len(exps)):
            v = grid[i, j]
            if not math.isfinite(v):  # not ranked or skipped: grey, hatched, labelled
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor="0.85",
                                       hatch="//", edgecolor="0.6", lw=0))  # fmt: skip
            ax.text(j, i, text[i][j], ha="center", va="center",
                    color="k" if not math.isfinite(v) or v >= 0.5 else "w")  # fmt: skip
    ax.set_xticks(range(len(exps)), exps, rotation=35, ha="right")
    ax.set_yticks(range(len(names)), [_short(a, board) if a == BAND else a for a in names])
    ax.set_xlabel("experiment")
    ax.set_ylabel("learner")
    fig.colorbar(
        im, ax=ax, label=f"IQM geometry at competence ({m})\n(0 = random walk, 1 = perfect)"
    )
    grey = Patch(facecolor="0.85", hatch="//", edgecolor="0.6",
                 label=f"no score: skipped, or fewer than {MIN_RUNS} competent runs")  # fmt: skip
    legend = fitted_legend(fig, [grey], [str(grey.get_label())], 1)
    layout(fig, f"{board.suite.tag}: geometry at competence per cell", legend)
    return fig


def _heatmap_figure(folder: Path, board: Board) -> Path:
    return save(heatmap_figure(board), folder / "heatmap.png")


def _steps_panel(ax: Any, board: Board, e: str, colors: dict[str, str]) -> None:
    from matplotlib.ticker import EngFormatter, MaxNLocator

    m = board.measures[0]
    found = [a for a in board.learners if board.cell(a, e).steps]
    if not found:
        ran = any(board.cell(a, e).n for a in board.learners)
        say(ax, "no run became competent" if ran else "not run")
        return
    band = [x for d in board.band.get(e, {}).get(m, {}).values() for x in d]
    if band:
        lo, hi = np.percentile(band, [5, 95])
        ax.axhspan(lo, hi, color="0.5", alpha=0.2, lw=0)
    for a in found:
        c = board.cell(a, e)
        ax.scatter(c.steps, c.scores[m], s=18, color=colors[a],
                   marker="o" if c.ranked else "x", label=a)  # fmt: skip
    ax.xaxis.set_major_locator(MaxNLocator(3))
    ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 12k: no merged tick labels
    ax.set_xlabel("steps to competence")
    ax.set_ylabel("geometry at competence\n(0 = random, 1 = perfect)")


def steps_figure(board: Board) -> Any:
    """Draw steps to competence against geometry at competence, per experiment."""
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI

    exps = board.experiments
    cols = min(4, len(exps))
    rows = math.ceil(len(exps) / cols)
    fig = Figure(figsize=(4.3 * cols + 0.6, 3.4 * rows + 1.6), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    colors = {a: f"C{i % 10}" for i, a in enumerate(board.learners)}
    for ax, e in zip(axes, exps, strict=False):
        ax.set_title(e)
        _steps_panel(ax, board, e, colors)
    for ax in axes[len(exps) :]:
        ax.set_visible(False)
    handles: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    found = [(handles[a], a) for a in board.learners if a in handles]
    legend = fitted_legend(fig, [h for h, _ in found], [a for _, a in found],
                           min(len(found), 8)) if found else None  # fmt: skip
    layout(fig, f"{board.suite.tag}: sample efficiency vs geometry at competence (x: fewer "
           f"than {MIN_RUNS} competent runs; grey: the optimal-policy band's draws, 5-95 %)",
           legend)  # fmt: skip
    return fig


def _steps_figure(folder: Path, board: Board) -> Path:
    return save(steps_figure(board), folder / "steps.png")


def _renderer(fig: Any) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = fig.canvas if hasattr(fig.canvas, "get_renderer") else FigureCanvasAgg(fig)
    return canvas.get_renderer()


def fitted_legend(fig: Any, handles: list[Any], labels: list[str], ncols: int) -> Any:
    """Return a legend at the bottom centre in at most ``ncols`` columns (fewer if too wide)."""
    width = fig.get_figwidth() * fig.dpi
    for n in range(max(ncols, 1), 0, -1):
        legend = fig.legend(handles, labels, loc="lower center", ncols=n, frameon=False)
        if n == 1 or legend.get_window_extent(_renderer(fig)).width <= 0.98 * width:
            return legend
        legend.remove()
    return None  # pragma: no cover (n == 1 returns)


def layout(fig: Any, title: str, legend: Any = None) -> None:
    """Put ``title`` on top and the panels between it and ``legend`` (tight_layout, no overlap)."""
    renderer = _renderer(fig)
    height = fig.get_figheight() * fig.dpi
    sup = fig.suptitle(title, wrap=True, y=1 - 6 / height, va="top")
    top = sup.get_window_extent(renderer).height + 4
    bottom = legend.get_window_extent(renderer).height + 6 if legend is not None else 0
    fig.tight_layout(rect=(0, bottom / height, 1, 1 - top / height))


def say(ax: Any, text: str) -> None:
    """Write why a panel has nothing to draw in its middle, and hide its ticks."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


def save(fig: Any, path: Path) -> Path:
    """Write ``fig`` as a 256-colour PNG (:func:`embedding.figures.save_figure`)."""
    from smembed.embedding.figures import save_figure

    return save_figure(fig, path, palette=True)
