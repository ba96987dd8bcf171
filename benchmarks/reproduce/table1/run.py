"""Table I's run: every method and agent measured per seed, and the rows aggregated."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import write_csv
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.reproduce.table1.analysis import _group, _summary, _within_action_type

TAKES_IMAGE = True
SHARED_WORK = EyeWork


def _rows(config: ReproduceConfig, work: EyeWork) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    labels = list(_eye.AGENTS)
    steps: list[tuple[int, str | None]] = [(seed, None) for seed in range(config.seeds)]
    steps += [(seed, label) for seed in range(config.seeds) for label in labels]
    for seed, label in config.progress_bar(steps, desc="table1"):
        if label is None:
            for name, report in work.method_reports(seed).items():
                rows.append(_row(name, _group(name), seed, report, report.timings["total"]))
        else:
            run = work.agent_run(label, seed)
            rows.append(_row(label, "SB3", seed, run.report, run.wall_time, run.n_timesteps))
    return rows


def _row(
    method: str,
    group: str,
    seed: int,
    report: Any,
    seconds: float,
    timesteps: int | None = None,
) -> dict[str, Any]:
    ballistic = report.method == "ballistic" or (
        report.trajectories is not None and int(report.trajectories.lengths.max()) <= 1
    )
    return {
        "method": method,
        "group": group,
        "env": "RovingEyeBallistic-v0" if ballistic else "RovingEye-v0",
        "seed": seed,
        "n_starts": report.n_points,
        "mean_score": report.mean_score,
        "procrustes_error": report.procrustes_error,
        "error_reached": None if ballistic else _eye.reached_error(report),
        "success_rate": report.success_rate,
        "mean_length": report.mean_length,
        "timesteps": timesteps,
        "seconds": seconds,
    }


def _aggregate(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for method in dict.fromkeys(r["method"] for r in rows):
        mine = [r for r in rows if r["method"] == method]
        agg: dict[str, Any] = {k: mine[0][k] for k in ("method", "group", "env")}
        agg["n_seeds"] = len(mine)
        for key in (
            "mean_score",
            "procrustes_error",
            "error_reached",
            "success_rate",
            "mean_length",
            "seconds",
        ):
            v = [r[key] for r in mine if r[key] is not None]
            agg[f"{key}_mean"] = float(np.mean(v)) if v else None
            agg[f"{key}_sd"] = float(np.std(v, ddof=1)) if len(v) > 1 else None
        out.append(agg)
    return out


def run(config: ReproduceConfig, out: Path, work: EyeWork | None = None) -> Summary:
    """Measure every method on every seed; write the CSVs, the figure and the table."""
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.table1.figures import _figure

    work = EyeWork(config) if work is None else work
    rows = _rows(config, work)
    agg = _aggregate(rows)
    write_csv(out / "table1.csv", agg)
    write_csv(out / "table1_seeds.csv", rows)
    write_csv(out / "table1_spearman.csv", _within_action_type(agg))
    figure = _figure(agg, out, work.world)
    return _summary(config, work, agg, rows, figure)
