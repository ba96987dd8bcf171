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


def _no_bar(board: Board, algo: str, geometry: bool) -> str:
    """Why a learner has no bar in a panel of ``iqm.png``."""
    if not geometry:  # a quality panel: no done run on the worlds of that quality
        return "not run on these worlds"
    if board.rows[algo]["n"]:
        return "not ranked (too few runs)"
    return (
        "failed (see the leaderboard)" if algo in board.failed else "not run (skipped everywhere)"
    )


def _iqm_figure(folder: Path, board: Board) -> Path:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    ms, kinds = board.measures, _kinds(board)
    order = sorted(board.learners, key=lambda a: -_finite(board.rows[a][ms[0]][0]))
    names = [*order, *(r for r in (RANDOM, ORACLE, BAND) if r in board.rows)]
    panels = [(m, f"geometry at competence\n({m})") for m in ms]
    panels += [(f"quality_{k}", f"quality: {QUALITY_NAMES.get(k, k)}") for k in kinds]
    fig = Figure(figsize=(3.2 * len(panels) + 1.5, 0.42 * len(names) + 2.0), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(1, len(panels), sharey=True))
    for ax, (key, title) in zip(axes, panels, strict=True):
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
                why = _no_bar(board, a, key in ms)
                ax.text(lo_x, y, f" {why}", va="center", fontsize="x-small")
                continue
            color = "0.55" if a in REFERENCES else "tab:blue"
            ax.barh(y, max(hi - lo, 1e-3), left=lo, height=0.6, color=color, alpha=0.55)
            ax.plot([p, p], [y - 0.3, y + 0.3], color="k")
        ax.set_yticks(range(len(names)), [_short(a, board) for a in names])
        ax.set_title(title, fontsize="small")
    axes[0].invert_yaxis()
    fig.suptitle(
        f"{board.suite.tag}: IQM over competent runs (95 % CI); grey span: optimal-policy band "
        "(5-95 %)",
        fontsize="medium",
    )
    fig.tight_layout()
    return save_figure(fig, folder / "iqm.png", palette=True)


def _short(a: str, board: Board) -> str:
    if a == BAND:
        return "optimal (band)"
    if a in REFERENCES:
        return a
    return a if board.rows[a]["ranked"] else f"{a} (not ranked)"


def _profiles_figure(folder: Path, board: Board) -> Path:
    from matplotlib.figure import Figure

    from smembed.benchmarks.suite.stats import performance_profile
    from smembed.embedding.figures import DPI, save_figure

    m = board.measures[0]
    fig = Figure(figsize=(6.5, 4.2), dpi=DPI)
    ax = fig.subplots()
    for a in board.learners:
        ranked = board.ranked(a)
        if not ranked:
            continue
        prof, lo, hi = performance_profile(board.tasks(a, m, ranked), TAUS, reps=300)
        (line,) = ax.plot(TAUS, prof, label=a)
        ax.fill_between(TAUS, lo, hi, color=line.get_color(), alpha=0.15)
    band = [np.concatenate([np.array(v) for v in board.band[e][m].values()]) for e in board.band]
    if band:
        prof, lo, hi = performance_profile(band, TAUS, reps=300)
        ax.plot(TAUS, prof, color="0.4", ls="--", label="optimal-policy band")
        ax.fill_between(TAUS, lo, hi, color="0.5", alpha=0.15)
    ax.set_xlabel(rf"geometry at competence $\tau$ ({m}; 0 random walk, 1 perfect)")
    ax.set_ylabel(r"fraction of competent runs with score $> \tau$")
    ax.set_title(f"{board.suite.tag}: performance profiles (ranked cells)", fontsize="medium")
    ax.legend(fontsize="small")
    fig.tight_layout()
    return save_figure(fig, folder / "profiles.png", palette=True)


def _heatmap_figure(folder: Path, board: Board) -> Path:
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch, Rectangle

    from smembed.embedding.figures import DPI, save_figure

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
    fig = Figure(figsize=(1.15 * len(exps) + 3.5, 0.55 * len(names) + 2.2), dpi=DPI)
    ax = fig.subplots()
    im = ax.imshow(np.ma.masked_invalid(grid), cmap="viridis", vmin=0, vmax=1, aspect="auto")
    for i in range(len(names)):
        for j in range(len(exps)):
            v = grid[i, j]
            if not math.isfinite(v):  # not ranked or skipped: grey, hatched, labelled
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor="0.85",
                                       hatch="//", edgecolor="0.6", lw=0))  # fmt: skip
            ax.text(j, i, text[i][j], ha="center", va="center", fontsize="x-small",
                    color="k" if not math.isfinite(v) or v >= 0.5 else "w")  # fmt: skip
    ax.set_xticks(range(len(exps)), exps, rotation=35, ha="right")
    ax.set_yticks(range(len(names)), [_short(a, board) if a == BAND else a for a in names])
    fig.colorbar(im, ax=ax, label=f"IQM geometry at competence ({m})")
    grey = Patch(facecolor="0.85", hatch="//", edgecolor="0.6",
                 label=f"no score: skipped, or fewer than {MIN_RUNS} competent runs")  # fmt: skip
    ax.legend(handles=[grey], loc="upper center", bbox_to_anchor=(0.5, -0.35), fontsize="x-small",
              frameon=False)  # fmt: skip
    ax.set_title(f"{board.suite.tag}: geometry at competence per cell", fontsize="medium")
    fig.tight_layout()
    return save_figure(fig, folder / "heatmap.png", palette=True)


def _steps_figure(folder: Path, board: Board) -> Path:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    m, exps = board.measures[0], board.experiments
    cols = min(4, len(exps))
    rows = math.ceil(len(exps) / cols)
    fig = Figure(figsize=(max(3.3 * cols, 6.5), 2.9 * rows + 1.0), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    colors = {a: f"C{i % 10}" for i, a in enumerate(board.learners)}
    for ax, e in zip(axes, exps, strict=False):
        band = [x for d in board.band.get(e, {}).get(m, {}).values() for x in d]
        if band:
            lo, hi = np.percentile(band, [5, 95])
            ax.axhspan(lo, hi, color="0.5", alpha=0.2, lw=0)
        for a in board.learners:
            c = board.cell(a, e)
            if c.steps:
                ax.scatter(c.steps, c.scores[m], s=16, color=colors[a],
                           marker="o" if c.ranked else "x", label=a)  # fmt: skip
        ax.set_title(e, fontsize="small")
        ax.set_xlabel("steps to competence", fontsize="x-small")
        ax.tick_params(labelsize="x-small")
    for ax in axes[len(exps) :]:
        ax.set_axis_off()
    axes[0].set_ylabel(f"geometry at competence ({m})", fontsize="x-small")
    handles: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    found = [(handles[a], a) for a in board.learners if a in handles]
    if found:
        fig.legend([h for h, _ in found], [a for _, a in found], loc="lower center",
                   ncols=len(found), fontsize="small", frameon=False)  # fmt: skip
    fig.suptitle(
        f"{board.suite.tag}: sample efficiency vs geometry at competence\n(x: fewer than "
        f"{MIN_RUNS} competent runs; grey: the optimal-policy band's draws, 5-95 %)",
        fontsize="small",
    )
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    return save_figure(fig, folder / "steps.png", palette=True)
