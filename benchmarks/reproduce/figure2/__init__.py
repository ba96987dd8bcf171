"""Figure 2: the barrier situation, embodied Isomap in 2-D and 3-D against sensorimotor 2-D.

For every layout of :data:`benchmarks.reproduce._grid.LAYOUTS_COMPARED` and seed: LSPI trained
to its fixed point gives the (optimal) policy; its sensorimotor embedding (the paper's DTW,
2-D classical MDS) and embodied Isomap in 2-D and 3-D (the same starts, 10 000 random
exploration steps) are measured by Procrustes against the true poses. For 3-D Isomap the poses
are zero-padded (:func:`embedding.evaluate_isomap`), so the error is that of the best rotation
of the 3-D points onto the floor plane.

Dimensionality the way Isomap tests it (Tenenbaum, de Silva & Langford 2000): the residual
variance ``1 - R**2`` between each method's input distances (DTW; graph geodesics) and the
distances of its 1- to 6-dimensional MDS points (:func:`embedding.mds.residual_variance`).
Action Respecting Embedding (:func:`embedding.evaluate_are`, an SDP) runs on seed 0 only.

Files: ``figure2.png`` (seed 0: one column per layout, one row per method); ``figure2.csv`` (one
row per layout, seed and method); ``figure2_points.csv`` (the plotted points: each start's
true pose and aligned embedding, seed 0); ``figure2_residual_variance.csv`` (per layout, seed,
method and dimension); ``figure2_are.csv`` (ARE per layout, seed 0).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd, write_csv
from smembed.benchmarks.reproduce._grid import (
    LAYOUTS_COMPARED,
    draw_embedding,
    evaluation_starts,
    layout_rows,
    make_env,
    percentile_in,
    resolve_layout,
    tie_policies,
    ties_experiment,
    train_lspi,
)
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary, held_phrase
from smembed.embedding.figures import DPI, save_figure

CLAIM = (
    "Where a barrier separates states that are adjacent in the world, embodied Isomap needs "
    "three dimensions, while sensorimotor embedding of trajectories to the shared goal gives a "
    "good two-dimensional map."
)
METHODS = ("sensorimotor 2-D", "Isomap 2-D", "Isomap 3-D")
#: Residual variance is computed for 1 .. 6 dimensions; a method's dimension, declared before
#: any run, is the first k after which one more dimension explains less than RV_GAIN more.
DIMENSIONS = (1, 2, 3, 4, 5, 6)
RV_GAIN = 0.02


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Measure every layout and seed, draw seed 0, summarise per layout (module docstring)."""
    from smembed.embedding import evaluate, evaluate_isomap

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


def dimension(rv: Any) -> int:
    """First k of :data:`DIMENSIONS` after which one more explains less than :data:`RV_GAIN`."""
    v = np.asarray(rv, dtype=float)
    for i in range(len(v) - 1):
        if v[i] - v[i + 1] < RV_GAIN:
            return DIMENSIONS[i]
    return DIMENSIONS[-1]


def _with_dimensions(
    summary: Summary,
    rows: list[dict[str, Any]],
    rv: list[dict[str, Any]],
    are: list[dict[str, Any]],
) -> Summary:
    names = list(dict.fromkeys(r["layout"] for r in rows))
    iso_by_layout = {
        x: [r for r in rows if r["layout"] == x and r["method"] == "Isomap 2-D"] for x in names
    }

    def curve(name: str, method: str) -> np.ndarray:
        mine = [r for r in rv if r["layout"] == name and r["method"] == method]
        seeds = sorted({r["seed"] for r in mine})
        return np.mean(
            [[r["residual_variance"] for r in mine if r["seed"] == s] for s in seeds], axis=0
        )

    are_by = {r["layout"]: r for r in are}
    table_rows, dims = [], {}
    for name in names:
        sm, iso = curve(name, "sensorimotor 2-D"), curve(name, "Isomap 2-D")
        dims[name] = (dimension(sm), dimension(iso))
        a = are_by.get(name, {})
        table_rows.append(
            [name, " / ".join(f"{v:.3f}" for v in sm), dims[name][0],
             " / ".join(f"{v:.3f}" for v in iso), dims[name][1],
             float(np.mean([r["procrustes_error"] for r in iso_by_layout[name]])),
             a.get("procrustes_error"), a.get("weight_3")]
        )  # fmt: skip
    table = markdown_table(
        ["layout", "sensorimotor residual variance, 1-6 dims", "dimension",
         "Isomap residual variance, 1-6 dims", "dimension", "Isomap 2-D error",
         "ARE 2-D error (seed 0)", "ARE 3rd-component weight"],
        table_rows,
    )  # fmt: skip
    walled = [x for x in names if any("#" in r for r in layout_rows(LAYOUTS_COMPARED[x]))]
    iso3 = [x for x in walled if dims[x][1] >= 3]
    sm2 = [x for x in walled if dims[x][0] <= 2]
    summary.verdict += (
        f" By residual variance (the Isomap paper's test): embodied Isomap needs 3 or more "
        f"dimensions on {len(iso3)} of the {len(walled)} layouts with walls{_listing(iso3)}, "
        f"sensorimotor embedding 2 or fewer on {len(sm2)}{_listing(sm2)}."
    )
    summary.tables.append(table)
    skipped = [r["layout"] for r in are if r["procrustes_error"] is None]
    summary.notes += [
        "Residual variance (Tenenbaum, de Silva & Langford 2000): 1 - R^2 between a method's "
        "input distances (sensorimotor: DTW; Isomap: graph geodesics) and the Euclidean "
        "distances of its k-dimensional MDS points, mean over seeds. A method's dimension, "
        f"declared before the run: the first k after which one more dimension lowers the "
        f"residual variance by less than {RV_GAIN}. The padded Procrustes comparison above "
        "stays as the secondary measure.",
        "ARE (Bowling, Ghodsi & Wilkinson 2005; `embedding.evaluate_are`): maximum-variance "
        "unfolding of the exploration graph with action-respecting constraints, solved by "
        "cvxpy/SCS; seed 0 only (the SDP takes tens of seconds per layout)"
        + (f"; not run on {', '.join(skipped)} (too many poses)" if skipped else "")
        + ".",
    ]
    return summary


def _figure(shown: dict[tuple[str, str], Any], layouts: dict[str, tuple[str, ...]]) -> Any:
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(name for name, _ in shown))
    fig = Figure(figsize=(2.3 * len(names), 2.5 * len(METHODS) + 0.6), dpi=DPI)
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.07, top=0.9, wspace=0.25, hspace=0.35)
    axes = fig.subplots(len(METHODS), len(names), squeeze=False)
    for j, name in enumerate(names):
        for i, method in enumerate(METHODS):
            report = shown[name, method]
            draw_embedding(
                axes[i, j],
                layouts[name],
                report.poses,
                report.aligned_points,
                title=f"{name}\n{method}: error {report.procrustes_error:.3f}",
            )
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize="small", frameon=False)
    fig.suptitle(
        "Figure 2: embeddings of an optimal LSPI policy (seed 0) aligned on the true cells "
        "(Procrustes); walls grey, goal green; 3-D Isomap drawn in the floor plane",
        fontsize="medium",
    )
    return fig


def _summary(
    rows: list[dict[str, Any]],
    n_starts: int | None,
    config: ReproduceConfig,
    layouts: dict[str, tuple[str, ...]],
    ties: dict[str, list[float]],
) -> Summary:
    names = list(dict.fromkeys(r["layout"] for r in rows))
    table, beats = _table(rows, names, config.seeds, ties)
    walled = [x for x in names if any("#" in r for r in layouts[x])]
    return Summary(
        title="Figure 2: the barrier situation, Isomap 2-D / 3-D against sensorimotor 2-D",
        claim=CLAIM,
        verdict=_verdict(names, walled, beats),
        tables=[table],
        figures=["figure2.png"],
        notes=_notes(rows, names, walled, n_starts, ties, config),
    )


def _errors(
    rows: list[dict[str, Any]], name: str, method: str, key: str = "procrustes_error"
) -> np.ndarray:
    return np.array([r[key] for r in rows if r["layout"] == name and r["method"] == method])


def _table(
    rows: list[dict[str, Any]], names: list[str], n: int, ties: dict[str, list[float]]
) -> tuple[str, dict[str, list[str]]]:
    """Tabulate each layout's errors; return the table and where sensorimotor beats each Isomap."""
    table_rows = []
    beats: dict[str, list[str]] = {"Isomap 2-D": [], "Isomap 3-D": []}
    for name in names:
        sm = _errors(rows, name, "sensorimotor 2-D")
        cells: list[Any] = [name, *(mean_sd(list(_errors(rows, name, m))) for m in METHODS)]
        for other in beats:
            iso = _errors(rows, name, other)
            wins = int(np.sum(sm < iso))
            if sm.mean() < iso.mean():
                beats[other].append(name)
            cells.append(f"{'yes' if sm.mean() < iso.mean() else 'no'} ({wins}/{n} seeds)")
        third = {m: float(_errors(rows, name, m, "weight_3").mean()) for m in METHODS[:2]}
        cells.append(f"{third['sensorimotor 2-D']:.3f} / {third['Isomap 2-D']:.3f}")
        cells += [
            mean_sd(list(_errors(rows, name, "sensorimotor 2-D", key)))
            for key in ("coverage", "aliased_share", "graded_error")
        ]
        t = ties[name]
        cells.append(f"{min(t):.3f}-{max(t):.3f}; {percentile_in(float(sm.mean()), t)}")
        table_rows.append(cells)
    header = ["layout", *(f"{m} error" for m in METHODS),
              "sensorimotor < Isomap 2-D", "sensorimotor < Isomap 3-D",
              "3rd-component weight, sensorimotor / Isomap", "coverage", "DTW aliased share",
              "graded error", "optimal tie-breaks: range; LSPI's mean against them"]  # fmt: skip
    return markdown_table(header, table_rows), beats


def _verdict(names: list[str], walled: list[str], beats: dict[str, list[str]]) -> str:
    """Say on which layouts with walls sensorimotor 2-D beats both Isomaps, then the controls."""
    controls = [x for x in names if x not in walled]
    both = [x for x in walled if x in beats["Isomap 2-D"] and x in beats["Isomap 3-D"]]
    word = held_phrase(
        len(both),
        len(walled),
        every="held on all {n} layouts with walls",
        some=f"held on {{k}} of the {{n}} layouts with walls ({', '.join(both)})",
        none="did not hold on any of the {n} layouts with walls",
    )
    lost = [x for x in walled if x not in both]
    verdict = (
        f"{word}: there sensorimotor 2-D has a lower mean error than both embodied Isomap 2-D "
        f"and 3-D" + (f"; not on {', '.join(lost)}" if lost and both else "")
    )
    if controls:
        c2 = [x for x in controls if x in beats["Isomap 2-D"]]
        verdict += (
            f"; on the wall-free controls ({', '.join(controls)}) it beats Isomap 2-D on "
            f"{len(c2)} of {len(controls)}"
        )
    return verdict + "."


def _notes(
    rows: list[dict[str, Any]],
    names: list[str],
    walled: list[str],
    n_starts: int | None,
    ties: dict[str, list[float]],
    config: ReproduceConfig,
) -> list[str]:
    """Say the setup, LSPI's convergence, how to read the columns and what the spectra show."""
    heavier = [
        x
        for x in walled
        if _errors(rows, x, "Isomap 2-D", "weight_3").mean()
        > _errors(rows, x, "sensorimotor 2-D", "weight_3").mean()
    ]
    sm_rows = [r for r in rows if r["method"] == "sensorimotor 2-D"]
    optimal = sum(1 for r in sm_rows if r["optimality"] == 1.0)
    iso_sd = max(float(np.std(_errors(rows, x, m))) for x in names for m in METHODS[1:])
    starts = "all free non-goal cells" if n_starts is None else f"{n_starts} random cells"
    return [
        f"Starts: {starts} per layout. LSPI (`benchmarks/hyperparams/lspi.yml`) reached its "
        f"fixed point in {sum(r['lspi_converged'] for r in sm_rows)} of {len(sm_rows)} runs; "
        f"its policy is optimal (SPL 1: every start on a shortest path) in {optimal} of "
        f"{len(sm_rows)}.",
        f"The last column: the paper's error of the {len(next(iter(ties.values())))} optimal "
        f"policies with random tie-breaks of `smembed reproduce ties --seeds {config.seeds}` "
        f"({tie_policies(config.quick)} per seed, seeds 0..{config.seeds - 1}; the same policies "
        "and starts as its results) and where LSPI's mean error sits among them. `corridors` "
        "(corridors joined at one end) has unique "
        "shortest paths: no ties, and DTW aliases every pair of starts whose paths differ only "
        "in run lengths.",
        "Every layout tried is reported; none was tuned or dropped. `open` and `open-center` "
        "have no wall and are the control; `barrier-goal-below` and `barrier-goal-beside` are "
        "the `barrier` wall with the goal moved (bottom-left corner; row 3 at the wall's west "
        "end).",
        f"Embodied Isomap's largest sd over seeds is {iso_sd:.3f}: with 10 000 exploration steps "
        "the graph holds every transition, whatever the seed.",
        "3-D Isomap is scored against the poses zero-padded to 3-D: a third coordinate that the "
        "floor has not can only add error, so this measure cannot show Isomap gaining from a "
        "third dimension, only how far its 3-D map is from the floor plan.",
        "Whether a map *needs* a third dimension shows in its spectrum instead: the last column "
        "is the normalised weight of the third MDS component (of the ten largest eigenvalues; "
        "the scree plot's third point). Isomap's third component weighs more than the "
        f"sensorimotor one on {len(heavier)} of the {len(walled)} layouts with walls"
        f"{_listing(heavier)}.",
    ]


def _listing(names: list[str]) -> str:
    return f" ({', '.join(names)})" if names else ""
