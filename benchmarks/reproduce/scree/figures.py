"""The scree's figure: the normalised weight of the first ten components per method."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.embedding.figures import save_figure, scree_figure


def _figure(mean: dict[str, np.ndarray], work: EyeWork, n_seeds: int, path: Path) -> None:
    """Draw each method's mean weights per component (the scree) into ``path``."""
    fig = scree_figure(
        mean,
        title=f"RovingEye-v0 on {work.world}: scree, mean over {n_seeds} seed(s) "
        f"({work.budget.n_starts} starts)",
    )
    save_figure(fig, path, palette=True)
