"""Ties: the error over many exactly optimal policies that differ only in how they break ties.

On most layouts several moves are equally short from many cells. Every policy drawn here
(:class:`benchmarks.reproduce._grid.TieBreakPolicy`, an oracle that reads the shortest-path
distances) is optimal (SPL 1) and picks one of the shortest moves per cell at random; the
spread of its error says how much of a reported number is tie-breaking rather than policy
quality. Figures 1 and 2 place their own numbers in these distributions.

Files: ``ties.csv`` (layout, seed, policy, error under the paper's DTW and the graded distance,
aliased share), ``ties.png`` (the distributions per layout).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, write_csv
from smembed.benchmarks.reproduce._grid import (
    LAYOUTS_COMPARED,
    resolve_layout,
    tie_policies,
    ties_experiment,
)
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary, held_phrase
from smembed.embedding.figures import DPI, save_figure

CLAIM = (
    "Not in the paper: the error of an optimal policy's embedding should say how much geometry "
    "it knows, not how it breaks ties between equally short moves."
)
SPREAD = 0.05
CRITERION = (
    "Declared before any result was seen: tie-breaking is immaterial on a layout when the "
    f"5-95 % range of the error over the optimal policies is below {SPREAD}."
)


def n_policies(config: ReproduceConfig) -> int:
    """Optimal policies drawn per layout and seed (``_grid.tie_policies``)."""
    return tie_policies(config.quick)


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Draw the policies per layout and seed, measure, draw, summarise (module docstring)."""
    specs = list(LAYOUTS_COMPARED) if config.layout is None else [config.layout]
    if config.quick and config.layout is None:
        specs = specs[:2]
    rows: list[dict[str, Any]] = []
    for name, layout in config.progress_bar([resolve_layout(s) for s in specs], desc="ties"):
        rows += [{"layout": name, **r} for r in ties_experiment(layout, config.seeds, config.quick)]
    write_csv(out / "ties.csv", rows)
    save_figure(_figure(rows), out / "ties.png", palette=True)
    return _summary(rows, config)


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


def _summary(rows: list[dict[str, Any]], config: ReproduceConfig) -> Summary:
    names = list(dict.fromkeys(r["layout"] for r in rows))
    table_rows: list[list[Any]] = []
    immaterial: dict[str, list[str]] = {"procrustes_error": [], "graded_error": []}
    for n in names:
        cells: list[Any] = [n]
        for key in ("procrustes_error", "graded_error"):
            v = np.array([r[key] for r in rows if r["layout"] == n], dtype=float)
            lo, med, hi = np.percentile(v, [5, 50, 95])
            if hi - lo < SPREAD:
                immaterial[key].append(n)
            cells += [f"{v.min():.3f}", f"{lo:.3f} / {med:.3f} / {hi:.3f}", f"{v.max():.3f}"]
        aliased = [r["aliased_share"] for r in rows if r["layout"] == n]
        cells.append(f"{np.mean(aliased):.3f}")
        table_rows.append(cells)
    table = markdown_table(
        ["layout", "DTW min", "DTW 5 % / median / 95 %", "DTW max", "graded min",
         "graded 5 % / median / 95 %", "graded max", "DTW aliased share (mean)"],
        table_rows,
    )  # fmt: skip

    def held(key: str) -> str:
        which = ", ".join(immaterial[key])
        return held_phrase(
            len(immaterial[key]), len(names), every="held on all {k} layouts",
            some=f"held on {{k}} of {{n}} layouts ({which})", none="held on {k} of {n} layouts",
        )  # fmt: skip

    verdict = (
        f"under the paper's DTW, 'tie-breaking is immaterial' {held('procrustes_error')}; "
        f"under the graded distance it {held('graded_error')}."
    )
    n = n_policies(config)
    notes = [
        f"Criterion: {CRITERION}",
        f"{n} optimal policies per layout and seed ({n * config.seeds} per layout), every free "
        "non-goal cell a start; each policy fixes one random shortest move per cell "
        "(`TieBreakPolicy`, an oracle reading the shortest-path distances).",
        "The graded distance is `embedding.distances.GRADED` (`docs/measures.md`).",
    ]
    return Summary(
        title="Ties: the error over optimal policies with random tie-breaks (GridWorld-v0)",
        claim=CLAIM,
        verdict=verdict,
        tables=[table],
        figures=["ties.png"],
        notes=notes,
    )
