"""Figure 1's analysis: the claim, the verdict, the tables and the notes of its summary."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd
from smembed.benchmarks.reproduce._grid import percentile_in, tie_policies
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary, held_phrase

CLAIM = (
    "As LSPI improves the GridWorld policy, the Procrustes error of the sensorimotor embedding "
    "falls; it is compared with embodied Isomap, and a random-walk policy gives a poor embedding."
)


def _reference_means(refs: list[dict[str, Any]]) -> dict[str, float]:
    names = dict.fromkeys(r["method"] for r in refs)
    return {
        n: float(np.mean([r["procrustes_error"] for r in refs if r["method"] == n])) for n in names
    }


def _summary(
    curves: dict[str, Any],
    iterations: np.ndarray,
    refs: list[dict[str, Any]],
    converged_at: list[int | None],
    n_starts: int | None,
    config: ReproduceConfig,
    layout: str,
    ties: list[dict[str, Any]],
) -> Summary:
    err, measured = curves["procrustes_error"]
    success = curves["success_rate"][0]
    n = config.seeds
    return Summary(
        title=f"Figure 1: Procrustes error against LSPI policy iteration (GridWorld-v0, {layout})",
        claim=CLAIM,
        verdict=_verdict(err, measured, success, n, _reference_means(refs)),
        tables=[_iteration_table(curves, iterations, n), _reference_table(refs, err, success)],
        figures=["figure1.png"],
        notes=[_ties_note(curves, ties, config), *_notes(converged_at, n_starts, layout)],
    )


def _verdict(
    err: np.ndarray, measured: np.ndarray, success: np.ndarray, n: int, ref: dict[str, float]
) -> str:
    """Say if the last iteration's error is below the first's, and how it goes with success."""
    first, last = err[:, 0], err[:, -1]
    n_fell = int(np.sum(last < first))
    failing = err[measured & (success < 1)]
    reaching = err[measured & (success == 1)]
    verdict = (
        f"{held_phrase(n_fell, n)}: the error at the last iteration is below the first for "
        f"{n_fell}/{n} seeds ({mean_sd(list(first))} -> {mean_sd(list(last))})"
    )
    if failing.size and reaching.size and reaching.max() < failing.min():
        verdict += (
            f", but not steadily: it is at least {failing.min():.2f} at every iteration where "
            f"some start fails to reach the goal and at most {reaching.max():.2f} at every one "
            "where all reach it"
        )
    elif failing.size:
        verdict += (
            f"; at iterations where some start fails to reach the goal it is "
            f"{mean_sd(list(failing))}, where all reach it "
            f"{mean_sd(list(reaching)) if reaching.size else '(never)'}"
        )
    return verdict + (
        f"; embodied Isomap (2-D) gets {ref['embodied Isomap 2-D']:.3f}, "
        f"a random walk {ref['random walk']:.3f}."
    )


def _iteration_table(curves: dict[str, Any], iterations: np.ndarray, n: int) -> str:
    """Tabulate per iteration the paper's error and the measures beside it (mean, sd over seeds)."""
    err, measured = curves["procrustes_error"]

    def cell(q: str, it: int) -> str:
        return mean_sd([float(v) for v in curves[q][0][:, it] if not np.isnan(v)])

    return markdown_table(
        [
            "iteration",
            "Procrustes error",
            "coverage",
            "error, reached starts",
            "aliased share",
            "graded error",
            "optimality (SPL)",
            "seeds measured",
        ],
        [
            [
                int(it),
                mean_sd(list(err[:, it])),
                *(cell(q, it) for q in ("coverage", "error_reached", "aliased_share",
                                        "graded_error", "optimality")),
                f"{int(measured[:, it].sum())}/{n}",
            ]
            for it in iterations
        ],
    )  # fmt: skip


def _reference_table(refs: list[dict[str, Any]], err: np.ndarray, success: np.ndarray) -> str:
    """Tabulate the last iteration beside the references (embodied Isomap, the random walk)."""
    names = list(dict.fromkeys(r["method"] for r in refs))
    return markdown_table(
        ["reference", "Procrustes error", "reaching the goal"],
        [
            ["sensorimotor embedding, last iteration", mean_sd(list(err[:, -1])),
             mean_sd(list(success[:, -1]))],
            *[
                [
                    name,
                    mean_sd([r["procrustes_error"] for r in refs if r["method"] == name]),
                    mean_sd([r["success_rate"] for r in refs if r["method"] == name])
                    if name == "random walk"
                    else "-",
                ]
                for name in names
            ],
        ],
    )  # fmt: skip


def _ties_note(curves: dict[str, Any], ties: list[dict[str, Any]], config: ReproduceConfig) -> str:
    """Say where LSPI's final error and graded error sit among optimal random tie-breaks.

    The policies and starts are the ties experiment's own (:func:`ties_experiment`), so the range
    is the one ``results/ties`` holds for the same seeds.
    """
    n = config.seeds
    last = curves["procrustes_error"][0][:, -1]
    tie_errors = [r["procrustes_error"] for r in ties]
    tie_graded = [r["graded_error"] for r in ties]
    final_graded = float(np.nanmean(curves["graded_error"][0][:, -1]))
    return (
        f"Against the {len(ties)} optimal policies with random tie-breaks of `smembed reproduce "
        f"ties --seeds {n}` on this layout ({tie_policies(config.quick)} per seed, seeds 0..{n - 1}"
        f"; the same policies and starts as its results): their paper's error spans "
        f"{min(tie_errors):.3f}-"
        f"{max(tie_errors):.3f} (median {np.median(tie_errors):.3f}); LSPI's final error "
        f"{np.mean(last):.3f}: {percentile_in(float(np.mean(last)), tie_errors)}. Graded: "
        f"{min(tie_graded):.3f}-{max(tie_graded):.3f}; LSPI's final {final_graded:.3f}: "
        f"{percentile_in(final_graded, tie_graded)}."
    )


def _notes(converged_at: list[int | None], n_starts: int | None, layout: str) -> list[str]:
    """Say the setup, where LSPI converged, and why the error is high until every start succeeds."""
    conv = ", ".join("-" if c is None else str(c) for c in converged_at)
    starts = "every free non-goal cell" if n_starts is None else f"{n_starts} random cells"
    notes = [
        f"Layout `{layout}`. Starts: {starts}; trajectories capped at the env's 100 steps; "
        "LSPI with `benchmarks/hyperparams/lspi.yml` (tabular features, gamma 0.9, uniform "
        "samples).",
        f"LSPI reached its fixed point (no greedy action changes) at iteration {conv} (per "
        "seed); later iterations repeat that seed's last measurement (`measured` False in "
        "`figure1.csv`).",
        "Why the error stays high until every start succeeds: a start that never reaches the "
        "goal gives a 100-step sequence, and DTW between such a sequence and any short one is "
        "large, so the few capped trajectories dominate the distance matrix and its first two "
        "MDS coordinates separate them from the rest instead of laying out the grid. The measure "
        "is the paper's and is kept as is.",
    ]
    if layout == "open":
        notes.append(
            "Embodied Isomap's geodesic distances on the open grid are exact Manhattan "
            "distances (the exploration sees every transition), which classical MDS lays out "
            "almost perfectly; the sensorimotor embedding of the optimal policy does not reach "
            "that, since DTW between two shortest paths to the same corner is not their "
            "distance in the world."
        )
    return notes
