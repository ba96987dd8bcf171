"""Figure 2's run: LSPI, embodied Isomap and ARE per layout and seed, and the residual variance."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from smembed.benchmarks.common.tables import write_csv
from smembed.benchmarks.reproduce._grid import (
    LAYOUTS_COMPARED,
    evaluation_starts,
    layout_rows,
    make_env,
    resolve_layout,
    ties_experiment,
    train_lspi,
)
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.reproduce.figure2.analysis import DIMENSIONS, _summary, _with_dimensions


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Measure every layout and seed, draw seed 0, summarise per layout (the package docstring)."""
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.figure2.figures import _figure
    from smembed.embedding import evaluate, evaluate_isomap
    from smembed.embedding.figures import save_figure

    n_samples = 4000 if config.quick else None  # None: lspi.yml's 20000
    n_starts = 30 if config.quick else None
    if config.layout is None:
        layouts = {name: layout_rows(rows) for name, rows in LAYOUTS_COMPARED.items()}
    else:
        layouts = dict([resolve_layout(config.layout)])
    tasks = [(name, seed) for name in layouts for seed in range(config.seeds)]
    rows: list[dict[str, Any]] = []
    points: list[dict[str, Any]] = []
    shown: dict[tuple[str, str], Any] = {}
    shown_all: dict[tuple[str, int, str], Any] = {}
    for name, seed in config.progress_bar(tasks, desc="figure2 (layouts x seeds)"):
        env = make_env(layouts[name])
        model = train_lspi(env, seed, n_samples)
        starts = evaluation_starts(env, n_starts, seed)
        reports = {
            "sensorimotor 2-D": evaluate(model, env, starts, seed=seed),
            "Isomap 2-D": evaluate_isomap(env, starts, seed=seed),
            "Isomap 3-D": evaluate_isomap(env, starts, n_components=3, seed=seed),
        }
        shown_all[name, seed, "sensorimotor 2-D"] = reports["sensorimotor 2-D"]
        shown_all[name, seed, "Isomap 2-D"] = reports["Isomap 2-D"]
        for method, report in reports.items():
            rows.append(_row(name, seed, method, report, model))
            if seed == 0:
                shown[name, method] = report
                points += _points(name, method, report)
    ties = _ties(config, layouts, n_starts)
    write_csv(out / "figure2.csv", rows)
    write_csv(out / "figure2_points.csv", points)
    save_figure(_figure(shown, layouts), out / "figure2.png", palette=True)
    rv = _residual_variance_rows(shown_all)
    write_csv(out / "figure2_residual_variance.csv", rv)
    are = _are_rows(config, n_starts)
    write_csv(out / "figure2_are.csv", are)
    summary = _summary(rows, n_starts, config, layouts, ties)
    return _with_dimensions(summary, rows, rv, are)


def _residual_variance_rows(reports: dict[tuple[str, int, str], Any]) -> list[dict[str, Any]]:
    from smembed.embedding.mds import residual_variance

    out = []
    for (name, seed, method), report in reports.items():
        for k, v in zip(DIMENSIONS, residual_variance(report.distances, DIMENSIONS), strict=True):
            out.append(
                {"layout": name, "seed": seed, "method": method, "dimensions": k,
                 "residual_variance": float(v)}
            )  # fmt: skip
    return out


def _row(name: str, seed: int, method: str, report: Any, model: Any) -> dict[str, Any]:
    """Return the ``figure2.csv`` row of one layout, seed and method."""
    return {
        "layout": name,
        "seed": seed,
        "method": method,
        "procrustes_error": report.procrustes_error,
        "optimality": report.optimality,
        "success_rate": report.success_rate,
        "n_points": report.n_points,
        **report.measures,
        **{f"weight_{k}": float(report.weights[k - 1]) for k in (1, 2, 3)},
        "lspi_iterations": int(model.num_timesteps),
        "lspi_converged": bool(model.converged),
        "warnings": " | ".join(report.warnings),
    }


def _points(name: str, method: str, report: Any) -> list[dict[str, Any]]:
    """Return the ``figure2_points.csv`` rows of a drawn embedding (pose, aligned point)."""
    points = []
    for pose, q in zip(report.poses, report.aligned_points, strict=True):
        point = {"layout": name, "method": method, "row": float(pose[0]), "col": float(pose[1])}
        point.update({f"aligned_{k}": float(v) for k, v in enumerate(q)})
        points.append(point)
    return points


def _ties(
    config: ReproduceConfig, layouts: dict[str, tuple[str, ...]], n_starts: int | None
) -> dict[str, list[float]]:
    """Per layout, the errors of the ties experiment's optimal policies with random tie-breaks.

    Its own policies and starts (every free cell unless ``n_starts``), as ``results/ties`` holds.
    """
    ties: dict[str, list[float]] = {}
    for name in config.progress_bar(layouts, desc="figure2 (tie-breaks)"):
        own = None if n_starts is None else evaluation_starts(make_env(layouts[name]), n_starts, 0)
        ties[name] = [
            r["procrustes_error"]
            for r in ties_experiment(layouts[name], config.seeds, config.quick, own)
        ]
    return ties


def _are_rows(config: ReproduceConfig, n_starts: int | None) -> list[dict[str, Any]]:
    """ARE on seed 0's starts of every layout (quick: the first layout only)."""
    from smembed.embedding import evaluate_are

    names = list(LAYOUTS_COMPARED)[:1] if config.quick else list(LAYOUTS_COMPARED)
    out = []
    for name in config.progress_bar(names, desc="figure2 ARE"):
        env = make_env(LAYOUTS_COMPARED[name])
        starts = evaluation_starts(env, n_starts, 0)
        try:
            r = evaluate_are(env, starts, seed=0)
        except ValueError as e:  # too many poses for the SDP: reported, not hidden
            out.append({"layout": name, "seed": 0, "procrustes_error": None, "note": str(e)})
            continue
        out.append(
            {"layout": name, "seed": 0, "procrustes_error": r.procrustes_error,
             **{f"weight_{k}": float(r.weights[k - 1]) for k in (1, 2, 3)},
             "seconds": r.timings["total"], "note": ""}
        )  # fmt: skip
    return out
