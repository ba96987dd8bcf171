"""The levels report's figures: profiles, iqm, poi, curves, heatmap, steps.

Each ``*_figure`` function returns a :class:`matplotlib.figure.Figure` (no pyplot), and
:func:`write_figures` saves them into the run folder with
:func:`embedding.figures.save_figure`. Every figure is readable at 100 %: no text under
:data:`MIN_FONT` points at the figures' :data:`embedding.figures.DPI` (10 pt at 80 dpi are 11
pixels, 8.3 pt on a 96-dpi screen), the geometry axes name their scale (:data:`GEOMETRY`), and a
panel with nothing to draw says why ("not run", "no run reached ...") instead of showing empty
axes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import BAND, ECHO, ORACLE, RANDOM
from smembed.benchmarks.suite.leaderboard.figures import fitted_legend, layout, say
from smembed.benchmarks.suite.leaderboard.levels import LevelBoards
from smembed.benchmarks.suite.leaderboard.metrics import QUALITY_NAMES, _iqm
from smembed.benchmarks.suite.leaderboard.verdicts import (
    ALL,
    NOT_JUDGED,
    NULLS,
    Scope,
    domains,
    oriented,
    reference_scores,
    scope_iqm,
)
from smembed.benchmarks.suite.scores import MIN_RUNS, _by_run, _float

#: The smallest font size (points) of any text of these figures.
MIN_FONT = 10
#: The geometry axes' label.
GEOMETRY = "geometry 1 - E/E_random\n(0 = random walk, 1 = perfect recovery)"
#: Training progress grid of the curves (fractions of a run's timesteps).
PROGRESS = np.linspace(0.0, 1.0, 21)
VERDICT_COLORS = {"X knows more": "tab:green", "Y knows more": "tab:green",
                  "within the spread": "0.55", "depends on the level": "tab:orange",
                  "not told apart": "k"}  # fmt: skip


def _new(width: float, height: float) -> Any:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI

    return Figure(figsize=(width, height), dpi=DPI)


def _colors(learners: Sequence[str]) -> dict[str, str]:
    return {a: f"C{i % 10}" for i, a in enumerate(learners)}


def _quality_name(lb: LevelBoards, experiments: Sequence[str]) -> str:
    kinds = dict.fromkeys(lb.suite.experiments[e].quality for e in experiments)
    return ", ".join(QUALITY_NAMES.get(k, k) for k in kinds)


def _level_x(lb: LevelBoards, level: str, experiments: Sequence[str]) -> float:
    return float(np.mean([lb.suite.experiments[e].levels[level] for e in experiments]))


def _runs(lb: LevelBoards, algos: set[str], experiments: Sequence[str]) -> list[dict[str, Any]]:
    return [s for s in lb.reads if s["algo"] in algos and s["experiment"] in experiments]


# -- profiles.png --------------------------------------------------------------------------------
def _profile_panel(ax: Any, lb: LevelBoards, exps: list[str], colors: dict[str, str]) -> None:
    m, width = lb.measure, 0.006 * len(lb.board.learners)
    for i, a in enumerate(lb.board.learners):
        pts = [(_level_x(lb, lv, exps), scope_iqm(lb.boards[lv], a, exps)) for lv in lb.levels]
        pts = [(x + width * (i / max(len(lb.board.learners) - 1, 1) - 0.5), v)
               for x, v in pts if math.isfinite(v[0])]  # fmt: skip
        start = _runs(lb, {a}, exps)
        if pts:
            xs, (ys, lo, hi) = [p[0] for p in pts], np.array([p[1] for p in pts]).T
            ax.errorbar(xs, ys, yerr=[ys - lo, hi - ys], color=colors[a], marker="o", ms=5,
                        capsize=3, label=a)  # fmt: skip
        elif start:  # ranked at no level here: in the legend for its untrained policy's colour
            ax.plot([], [], color=colors[a], marker="o", ms=5, label=f"{a} (no level ranked)")
        if start:
            ax.plot(_iqm([s["start_quality"] for s in start]),
                    _iqm([s[f"start_score_{m}"] for s in start]), marker="x", ms=8, ls="",
                    color=colors[a])  # fmt: skip
    ax.plot([], [], "x", color="0.3", ms=8, label="untrained policy (per learner's colour)")
    for ref, style in ((RANDOM, "ks"), (ORACLE, "k*")):
        runs = [s for s in _runs(lb, {ref}, exps) if s.get("draw", "") == ""]
        if runs:
            label = "random walk (at its own quality)" if ref == RANDOM else "oracle"
            ax.plot(
                _iqm([s["quality"] for s in runs]),
                _iqm([s[f"final_score_{m}"] for s in runs]),
                style,
                ms=8,
                label=label,
            )
    band = [x for e in exps for x in reference_scores(lb.reads, e, BAND, m)]
    if band:
        lo, med, hi = np.percentile(band, [5, 50, 95])
        ax.errorbar(
            [1.04],
            [med],
            yerr=[[med - lo], [hi - med]],
            color="0.4",
            marker="_",
            ms=14,
            elinewidth=6,
            alpha=0.6,
            label="optimal-policy band (5-95 %)",
        )
    for null in sorted({s["algo"] for s in lb.reads if s["algo"] in NULLS}):
        runs = _runs(lb, {null}, exps)
        ax.plot(
            _iqm([s["quality"] for s in runs]),
            _iqm([s[f"final_score_{m}"] for s in runs]),
            "kD",
            ms=7,
            label=f"pose {null} (null model)" if null == ECHO else null,
        )


def profiles_figure(lb: LevelBoards, flags: Mapping[str, Any]) -> Any:
    """Geometry against quality per learner per domain: IQM with 95 % intervals at each level."""
    groups = domains(lb.board.experiments)
    fig = _new(5.4 * len(groups) + 0.6, 5.6)
    axes = np.atleast_1d(fig.subplots(1, len(groups), squeeze=False)).ravel()
    colors = _colors(lb.board.learners)
    for ax, (d, exps) in zip(axes, groups.items(), strict=True):
        if not _runs(lb, set(lb.board.learners), exps):
            say(ax, "not run")
            ax.set_title(d)
            continue
        _profile_panel(ax, lb, exps, colors)
        ax.set_xlim(-0.05, 1.1)
        ax.set_xlabel(f"quality ({_quality_name(lb, exps)})")
        ax.set_ylabel(GEOMETRY)
        flagged = [e for e in exps if e in flags]
        ax.set_title(d + (f"\n({len(flagged)} cannot credit knowledge)" if flagged else ""))
    layout(fig, f"{lb.suite.tag}: geometry against quality (IQM, 95 % CI, at each level: "
           f"{', '.join(lb.levels)})", _legend(fig, axes, lb.board.learners))  # fmt: skip
    return fig


def _legend(fig: Any, axes: Any, first: Sequence[str] = ()) -> Any:
    """One legend under the panels for every label of ``axes``, in as many columns as fit.

    Labels of ``first`` (learners: ``a`` or ``a (...)``) come first in that order, then the rest.
    """
    handles: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    if not handles:
        return None
    rank = {lab: next((i for i, a in enumerate(first) if lab == a or lab.startswith(f"{a} (")),
                      len(first)) for lab in handles}  # fmt: skip
    handles = dict(sorted(handles.items(), key=lambda kv: rank[kv[0]]))
    return fitted_legend(fig, list(handles.values()), list(handles), min(5, len(handles)))


# -- iqm.png -------------------------------------------------------------------------------------
def _iqm_panel(ax: Any, lb: LevelBoards, level: str, exps: list[str]) -> None:
    from smembed.benchmarks.suite.stats import band_spread

    board, m = lb.boards[level], lb.measure
    rows = {a: scope_iqm(board, a, exps) for a in board.learners
            if any(board.cell(a, e).n for e in exps)}  # fmt: skip
    names = sorted(
        rows,
        key=lambda a: (
            -sum(board.cell(a, e).ranked for e in exps),
            -(rows[a][0] if math.isfinite(rows[a][0]) else -9),
        ),
    )
    strata = board.band_strata(m, exps)
    if strata:
        _, blo, bhi = band_spread(strata, reps=max(lb.reps, 200))
        ax.axvspan(blo, bhi, color="0.5", alpha=0.25, lw=0, label="optimal-policy band")
    ranked = {a: sum(board.cell(a, e).ranked for e in exps) for a in names}
    for y, a in enumerate(names):
        p, lo, hi = rows[a]
        if not math.isfinite(p):
            k = sum(board.cell(a, e).k for e in exps)
            n = sum(board.cell(a, e).n for e in exps)
            why = "no geometry read" if ranked[a] else "too few runs"
            ax.text(0.0, y, f" {why} ({k}/{n} reached)", va="center")
            continue
        ax.barh(y, max(hi - lo, 2e-3), left=lo, height=0.6, color="tab:blue", alpha=0.55)
        ax.plot([p, p], [y - 0.3, y + 0.3], color="k")
    ax.set_yticks(range(len(names)), [f"{a} ({ranked[a]} exp.)" for a in names])
    ax.set_ylim(len(names) - 0.5, -0.5)
    ax.set_xlim(-0.05, 1.05)
    ax.set_xlabel(f"IQM geometry at {level}, 95 % CI\n(0 = random walk, 1 = perfect recovery)")


def iqm_figure(lb: LevelBoards) -> Any:
    """IQM geometry per learner at each level (columns), per domain (rows)."""
    groups = domains(lb.board.experiments)
    n = max(len(lb.board.learners), 1)
    fig = _new(5.2 * len(lb.levels) + 0.8, (0.42 * n + 2.1) * len(groups) + 0.6)
    axes = fig.subplots(len(groups), len(lb.levels), squeeze=False)
    for row, (d, exps) in zip(axes, groups.items(), strict=True):
        for ax, level in zip(row, lb.levels, strict=True):
            ax.set_title(f"{d}: {level} ({_level_x(lb, level, exps):g})")
            if not any(lb.boards[level].cell(a, e).n for a in lb.board.learners for e in exps):
                say(ax, "not run")
                continue
            _iqm_panel(ax, lb, level, exps)
    layout(fig, f"{lb.suite.tag}: IQM over the runs that reached each level (95 % CI); grey: "
           "optimal-policy band (5-95 %); (n exp.): experiments ranked on")  # fmt: skip
    return fig


# -- poi.png -------------------------------------------------------------------------------------
def _poi_panel(ax: Any, scope: Scope, level: str) -> None:
    # each pair from the side of the learner more likely to be better (P >= 0.5), as rliable
    pairs = [p if p["p_x_better"] >= 0.5 else oriented(p, p["y"]) for p in scope.pairs]
    for y, p in enumerate(pairs):
        color = VERDICT_COLORS.get(p["verdict"], "0.75")
        ax.plot([p["low"], p["high"]], [y, y], color=color, lw=6, alpha=0.6, solid_capstyle="butt")
        ax.plot([p["p_x_better"]], [y], "o", mfc=color, mec="k", ms=6)  # seen at zero width
    ax.axvline(0.5, color="0.3", ls="--", lw=1)
    ax.set_yticks(range(len(pairs)), [f"P({p['x']} > {p['y']})" for p in pairs])
    ax.set_ylim(len(pairs) - 0.5, -0.5)
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel(f"probability of improvement at {level}, 95 % CI (0.5: neither)")


def _why_no_pairs(scope: Scope) -> str:
    if scope.flagged and not scope.experiments:
        return "not judged: no experiment here can credit knowledge (a null model embeds it)"
    return f"not judged: no two learners have {MIN_RUNS} runs at the level on a shared experiment"


def poi_figure(lb: LevelBoards, scopes: Sequence[Scope]) -> Any:
    """Probability of improvement per pair with intervals, one panel per scope (rliable)."""
    from matplotlib.lines import Line2D

    heights = [max(len(s.pairs), 1) for s in scopes]
    fig = _new(9.0, 0.34 * sum(heights) + 1.9 * len(scopes) + 0.8)
    axes = fig.subplots(len(scopes), 1, squeeze=False, height_ratios=[h + 3 for h in heights])
    for ax, s in zip(axes[:, 0], scopes, strict=True):
        where = "every experiment that can credit knowledge" if s.name == ALL else s.name
        ax.set_title(f"{where} ({len(s.experiments)} experiment(s) judged)")
        if not s.pairs:
            say(ax, _why_no_pairs(s))
            continue
        if s.pairs[0]["verdict"] == NOT_JUDGED:
            ax.set_title(f"{s.name}: {NOT_JUDGED}")
        _poi_panel(ax, s, lb.primary)
    handles = [Line2D([], [], color=c, lw=5, alpha=0.6, label=v)
               for v, c in VERDICT_COLORS.items() if v != "Y knows more"]  # fmt: skip
    handles[0].set_label("knows more (X or Y)")
    legend = fitted_legend(fig, handles, [str(h.get_label()) for h in handles], 4)
    layout(fig, f"{lb.suite.tag}: P(X > Y) at {lb.primary}, coloured by the verdict", legend)
    return fig


# -- curves.png ----------------------------------------------------------------------------------
def run_curves(
    lb: LevelBoards, results: Sequence[dict[str, Any]], trials: Mapping[str, Any]
) -> list[dict[str, Any]]:
    """Each learner run's quality and geometry on :data:`PROGRESS` (timesteps / final)."""
    from smembed.benchmarks.suite.reading import is_bridge, is_embedded, level_quality

    m, learners = lb.measure, set(lb.board.learners)
    e_random = {(s["experiment"], s["seed"]): s[f"random_{m}"] for s in lb.reads}
    refs: dict[tuple[str, int], dict[str, float]] = {}
    for r in results:
        if r["algo"] in (RANDOM, ORACLE) and r.get("draw", "") in ("", None):
            key = (r["experiment"], int(_float(r["seed"])))
            refs.setdefault(key, {})[f"{r['algo']}_score"] = _float(r.get("mean_score"))
    out = []
    for rows in _by_run(results, dict(trials)).values():
        first = rows[0]
        if first["algo"] not in learners or first["experiment"] not in lb.suite.experiments:
            continue
        key = (first["experiment"], int(_float(first["seed"])))
        kind = lb.suite.experiments[key[0]].quality
        # the learner's own snapshots (a bridge is no policy it held: embedding.bridges)
        rows = sorted((r for r in rows if not is_bridge(r)), key=lambda r: _float(r["timesteps"]))
        t = np.array([_float(r["timesteps"]) for r in rows])
        t = t / t[-1] if t[-1] > 0 else np.linspace(0, 1, len(t))
        q = np.array([level_quality(r, kind, refs.get(key, {})) for r in rows])
        done = [is_embedded(r) for r in rows]
        g = np.array([1 - _float(r.get(m)) / e_random.get(key, math.nan) for r in rows])
        ok_q, ok_g = np.isfinite(q), np.isfinite(g) & np.array(done)
        out.append(
            {
                "algo": first["algo"],
                "experiment": key[0],
                "quality": np.interp(PROGRESS, t[ok_q], q[ok_q]) if ok_q.any() else None,
                "geometry": np.interp(PROGRESS, t[ok_g], g[ok_g]) if ok_g.any() else None,
            }
        )
    return out


def _curve_panel(ax: Any, curves: list[dict[str, Any]], key: str, colors: dict[str, str],
                 reps: int) -> bool:  # fmt: skip
    from smembed.benchmarks.suite.stats import iqm_interval

    drawn = False
    for a, color in colors.items():
        mine = [c for c in curves if c["algo"] == a and c[key] is not None]
        if not mine:
            continue
        exps = sorted({c["experiment"] for c in mine})
        stats = np.array([
            iqm_interval([[c[key][i] for c in mine if c["experiment"] == e] for e in exps],
                         reps=reps)
            for i in range(PROGRESS.size)
        ])  # fmt: skip
        ax.plot(PROGRESS, stats[:, 0], color=color, label=a)
        ax.fill_between(PROGRESS, stats[:, 1], stats[:, 2], color=color, alpha=0.15, lw=0)
        drawn = True
    return drawn


def curves_figure(
    lb: LevelBoards, results: Sequence[dict[str, Any]], trials: Mapping[str, Any]
) -> Any:
    """Quality and geometry against training progress, IQM with 95 % bands (rliable's curves)."""
    groups = domains(lb.board.experiments)
    curves = run_curves(lb, results, trials)
    colors = _colors(lb.board.learners)
    fig = _new(12.0, 3.9 * len(groups) + 1.4)
    axes = fig.subplots(len(groups), 2, squeeze=False)
    reps = min(lb.reps, 300)
    for (qa, ga), (d, exps) in zip(axes, groups.items(), strict=True):
        mine = [c for c in curves if c["experiment"] in exps]
        for ax, key, label in ((qa, "quality", f"quality ({_quality_name(lb, exps)})"),
                               (ga, "geometry", GEOMETRY)):  # fmt: skip
            ax.set_title(f"{d}: {key} over training")
            if not _curve_panel(ax, mine, key, colors, reps):
                say(ax, "not run" if not mine else f"no {key} measured")
                continue
            ax.set_xlabel("training progress (timesteps / the run's final timesteps)")
            ax.set_ylabel(label)
        for level in lb.levels:
            qa.axhline(_level_x(lb, level, exps), color="0.5", ls=":", lw=1)
    layout(fig, f"{lb.suite.tag}: IQM over runs with 95 % stratified bootstrap bands (quality "
           "from every evaluated snapshot, geometry from the embedded ones; dotted: the levels)",
           _legend(fig, axes.ravel()))  # fmt: skip
    return fig


# -- heatmap.png and steps.png -------------------------------------------------------------------
def heatmap_figure(lb: LevelBoards, flags: Mapping[str, Any]) -> Any:
    """IQM geometry at the primary level per learner and experiment, with k/n reached."""
    from matplotlib.patches import Patch, Rectangle

    board, m, exps = lb.board, lb.measure, lb.board.experiments
    grid = np.full((len(board.learners), len(exps)), np.nan)
    fig = _new(1.45 * len(exps) + 3.8, 0.62 * len(board.learners) + 3.0)
    ax = fig.subplots()
    texts = {}
    for (i, a), (j, e) in ((x, y) for x in enumerate(board.learners) for y in enumerate(exps)):
        c = board.cell(a, e)
        if c.ranked:
            grid[i, j] = _iqm(c.scores[m])
        texts[(i, j)] = (f"{grid[i, j]:.2f}\n{c.rate()}" if c.ranked else
                         "skipped" if (a, e) in board.skipped else
                         f"too few\n{c.rate()}" if c.n else "not run")  # fmt: skip
    im = ax.imshow(np.ma.masked_invalid(grid), cmap="viridis", vmin=0, vmax=1, aspect="auto")
    for (i, j), text in texts.items():
        v = grid[i, j]
        if not math.isfinite(v):
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor="0.85", hatch="//",
                                   edgecolor="0.6", lw=0))  # fmt: skip
        ax.text(j, i, text, ha="center", va="center",
                color="k" if not math.isfinite(v) or v >= 0.5 else "w")  # fmt: skip
    ax.set_xticks(range(len(exps)), [e + (" (†)" if e in flags else "") for e in exps],
                  rotation=30, ha="right")  # fmt: skip
    ax.set_yticks(range(len(board.learners)), board.learners)
    ax.set_xlabel("experiment")
    ax.set_ylabel("learner")
    fig.colorbar(im, ax=ax, label=f"IQM geometry at {lb.primary}\n(0 = random walk, 1 = perfect)")
    grey = Patch(facecolor="0.85", hatch="//", edgecolor="0.6",
                 label=f"no score: skipped, or fewer than {MIN_RUNS} runs reached {lb.primary}"
                 + ("; (†) cannot credit knowledge" if flags else ""))  # fmt: skip
    legend = fitted_legend(fig, [grey], [str(grey.get_label())], 1)
    layout(fig, f"{lb.suite.tag}: geometry at {lb.primary} per cell (k/n: runs that reached it)",
           legend)  # fmt: skip
    return fig


def _steps_panel(ax: Any, lb: LevelBoards, e: str, colors: dict[str, str]) -> bool:
    from matplotlib.ticker import EngFormatter, MaxNLocator

    m, board = lb.measure, lb.board
    band = reference_scores(lb.reads, e, BAND, m)
    drawn = False
    for a in board.learners:
        c = board.cell(a, e)
        if c.steps:
            ax.scatter(c.steps, c.scores[m], s=22, color=colors[a],
                       marker="o" if c.ranked else "x", label=a)  # fmt: skip
            drawn = True
    if not drawn:
        return False
    if band:
        lo, hi = np.percentile(band, [5, 95])
        ax.axhspan(lo, hi, color="0.5", alpha=0.2, lw=0)
    ax.xaxis.set_major_locator(MaxNLocator(3))
    ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 12k, not 12000 (no merged labels)
    ax.set_xlabel(f"steps to {lb.primary}")
    return True


def steps_figure(lb: LevelBoards, flags: Mapping[str, Any] | None = None) -> Any:
    """Draw the steps to the primary level against the geometry read there, per experiment.

    An experiment of ``flags`` (it cannot credit knowledge) is titled so.
    """
    exps = lb.board.experiments
    cols = min(4, len(exps))
    rows = math.ceil(len(exps) / cols)
    fig = _new(4.0 * cols + 0.8, 3.4 * rows + 1.6)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    colors = _colors(lb.board.learners)
    for ax, e in zip(axes, exps, strict=False):
        ax.set_title(e + ("\n(cannot credit knowledge)" if e in (flags or {}) else ""))
        ran = any(lb.board.cell(a, e).n for a in lb.board.learners)
        if not _steps_panel(ax, lb, e, colors):
            say(ax, f"no run reached {lb.primary}" if ran else "not run")
            continue
        ax.set_ylabel(f"geometry at {lb.primary}\n(0 = random, 1 = perfect)")
    for ax in axes[len(exps) :]:
        ax.set_visible(False)
    layout(fig, f"{lb.suite.tag}: sample efficiency against geometry at {lb.primary} (x: "
           f"fewer than {MIN_RUNS} runs reached it; grey: the band's draws, 5-95 %)",
           _legend(fig, axes))  # fmt: skip
    return fig


def write_figures(
    folder: Path,
    lb: LevelBoards,
    scopes: Sequence[Scope],
    flags: Mapping[str, Any],
    data: tuple[Sequence[dict[str, Any]], Mapping[str, Any]],
) -> list[Path]:
    """Save every figure of the levels report into ``folder``; ``data`` is (results, trials)."""
    from smembed.embedding.figures import save_figure

    results, trials = data
    figures = {
        "profiles.png": profiles_figure(lb, flags),
        "iqm.png": iqm_figure(lb),
        "poi.png": poi_figure(lb, scopes),
        "curves.png": curves_figure(lb, results, trials),
        "heatmap.png": heatmap_figure(lb, flags),
        "steps.png": steps_figure(lb, flags),
    }
    return [save_figure(fig, folder / name, palette=True) for name, fig in figures.items()]
