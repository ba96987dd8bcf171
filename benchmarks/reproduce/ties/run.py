"""The ties experiment's run: optimal policies with random tie-breaks per layout and seed."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from smembed.benchmarks.common.tables import write_csv
from smembed.benchmarks.reproduce._grid import LAYOUTS_COMPARED, resolve_layout, ties_experiment
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.reproduce.ties.analysis import _summary


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Draw the policies per layout and seed, measure, draw, summarise (the package docstring)."""
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.ties.figures import _figure
    from smembed.embedding.figures import save_figure

    specs = list(LAYOUTS_COMPARED) if config.layout is None else [config.layout]
    if config.quick and config.layout is None:
        specs = specs[:2]
    rows: list[dict[str, Any]] = []
    for name, layout in config.progress_bar([resolve_layout(s) for s in specs], desc="ties"):
        rows += [{"layout": name, **r} for r in ties_experiment(layout, config.seeds, config.quick)]
    write_csv(out / "ties.csv", rows)
    save_figure(_figure(rows), out / "ties.png", palette=True)
    return _summary(rows, config)
