"""Figure 2's analysis: the claim, each method's dimension, the verdict, tables and notes."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd
from smembed.benchmarks.reproduce._grid import (
    LAYOUTS_COMPARED,
    layout_rows,
    percentile_in,
    tie_policies,
)
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary, held_phrase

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
