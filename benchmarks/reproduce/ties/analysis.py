"""The ties experiment's analysis: the claim, its criterion, the verdict and the table."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table
from smembed.benchmarks.reproduce._grid import tie_policies
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary, held_phrase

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
