"""Figure 6's run: seed 0's embeddings of every panel, and every seed's errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import write_csv
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.reproduce.figure6.analysis import PANELS, _summary

TAKES_IMAGE = True
SHARED_WORK = EyeWork


def run(config: ReproduceConfig, out: Path, work: EyeWork | None = None) -> Summary:
    """Embed seed 0's starts (and measure every seed); write the figure, points and table."""
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.figure6.figures import _figure

    work = EyeWork(config) if work is None else work
    errors: dict[str, list[float]] = {m: [] for m in PANELS}
    shown = {}
    for seed in config.progress_bar(range(config.seeds), desc="figure6"):
        reports = work.method_reports(seed)
        for m in PANELS:
            errors[m].append(float(reports[m].procrustes_error))
        if seed == 0:
            shown = {m: reports[m] for m in PANELS}
    poses = shown[_eye.GRADIENT].poses
    for m in PANELS:  # every panel embeds the same starts, in the same order
        np.testing.assert_array_equal(shown[m].poses, poses)
    _figure(work, shown, poses, out / "figure6.png")
    write_csv(out / "figure6_points.csv", _point_rows(poses, shown))
    write_csv(
        out / "figure6_errors.csv",
        [
            {"method": m, "seed": s, "procrustes_error": e}
            for m in PANELS
            for s, e in enumerate(errors[m])
        ],
    )
    return _summary(work, errors, len(poses), config)


def _point_rows(poses: np.ndarray, shown: dict[str, Any]) -> list[dict[str, Any]]:
    """Per point and panel: the true pose, the aligned point and the raw embedding."""
    rows = []
    for i, (x, y) in enumerate(poses):
        for m in ("ground truth", *PANELS):
            r = None if m == "ground truth" else shown[m]
            rows.append(
                {
                    "method": m,
                    "seed": 0,
                    "point": i,
                    "true_x": float(x),
                    "true_y": float(y),
                    "aligned_x": float(x if r is None else r.aligned_points[i, 0]),
                    "aligned_y": float(y if r is None else r.aligned_points[i, 1]),
                    "embedding_0": None if r is None else float(r.points[i, 0]),
                    "embedding_1": None if r is None else float(r.points[i, 1]),
                }
            )
    return rows
