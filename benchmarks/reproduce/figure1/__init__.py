"""Figure 1: LSPI on GridWorld-v0, Procrustes error against policy iteration.

Per seed, ``smembed train``'s machinery (:func:`benchmarks.train.prepare`) trains LSPI on the
default 10 x 10 ``open`` layout with a :class:`~embedding.callback.SensorimotorEmbeddingCallback`
that measures the sensorimotor embedding (the paper's DTW, 2-D classical MDS, Procrustes) of the
greedy policy before the first and after every policy iteration. On the same starts, embodied
Isomap (2-D) and a random-walk policy give the reference lines.

Files: ``figure1.png``; ``figure1.csv`` (seed, iteration and what was measured there; after LSPI
reached its fixed point, rows carry its last value forward with ``measured`` False);
``figure1_mean.csv`` (mean and sd over seeds per iteration, as plotted); ``figure1_references.csv``
(Isomap and random walk per seed).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd, write_csv
from smembed.benchmarks.reproduce._grid import (
    band,
    carry_forward,
    make_env,
    percentile_in,
    resolve_layout,
    tie_policies,
    ties_experiment,
)
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary, held_phrase
from smembed.embedding.figures import DPI, save_figure

CLAIM = (
    "As LSPI improves the GridWorld policy, the Procrustes error of the sensorimotor embedding "
    "falls; it is compared with embodied Isomap, and a random-walk policy gives a poor embedding."
)
QUANTITIES = (
    "procrustes_error", "coverage", "error_reached", "aliased_share", "graded_error",
    "optimality", "success_rate", "mean_length", "negative_share",
)  # fmt: skip


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Train LSPI per seed, measure every iteration, draw and summarise (module docstring)."""
    from smembed.benchmarks.train import TrainConfig, prepare

    n_samples = 4000 if config.quick else None  # None: lspi.yml's 20000
    n_starts = 30 if config.quick else None  # None: every free non-goal cell
    layout_name, rows_ = resolve_layout(config.layout or "open")
    rows: list[dict[str, Any]] = []
    refs: list[dict[str, Any]] = []
    histories: list[list[dict[str, Any]]] = []
    converged_at: list[int | None] = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in config.progress_bar(range(config.seeds), desc="figure1 (LSPI seeds)"):
            prepared = prepare(
                TrainConfig(
                    algo="lspi", env="GridWorld-v0", seed=seed, n_timesteps=n_samples,
                    env_kwargs={"layout": list(rows_)},
                    n_eval_starts=n_starts, tensorboard_log=None, log_folder=tmp, figures=False,
                    verbose=0,
                )
            )  # fmt: skip
            result = prepared.train()
            history = result["history"]
            histories.append(history)
            converged_at.append(history[-1]["timesteps"] if prepared.model.converged else None)
            starts = prepared.embedding_callback.starts
            refs += _reference_rows(make_env(rows_), starts, seed)
    curves = {
        q: carry_forward([[np.nan if r[q] is None else r[q] for r in h] for h in histories])
        for q in QUANTITIES
    }
    # the ties experiment's own policies and starts (every free cell), as results/ties holds
    ties = ties_experiment(rows_, config.seeds, config.quick, None if n_starts is None else starts)
    measured = curves["procrustes_error"][1]
    iterations = np.arange(measured.shape[1])
    for seed in range(config.seeds):
        for it in iterations:
            row: dict[str, Any] = {"seed": seed, "iteration": int(it)}
            row.update({q: float(curves[q][0][seed, it]) for q in QUANTITIES})
            row["measured"] = bool(measured[seed, it])
            rows.append(row)
    write_csv(out / "figure1.csv", rows)
    means = _means(curves, iterations)
    write_csv(out / "figure1_mean.csv", means)
    write_csv(out / "figure1_references.csv", refs)
    save_figure(
        _figure(curves, iterations, refs, config.seeds, layout_name), out / "figure1.png",
        palette=True,
    )  # fmt: skip
    return _summary(curves, iterations, refs, converged_at, n_starts, config, layout_name, ties)


def _reference_rows(env: Any, starts: np.ndarray, seed: int) -> list[dict[str, Any]]:
    """Embodied Isomap's and the random walk's errors on the starts LSPI is measured on."""
    from smembed.embedding import evaluate_isomap, evaluate_random_walk

    return [
        {
            "method": name,
            "seed": seed,
            "procrustes_error": report.procrustes_error,
            "success_rate": report.success_rate,
            "n_points": report.n_points,
        }
        for name, report in (
            ("embodied Isomap 2-D", evaluate_isomap(env, starts, seed=seed)),
            ("random walk", evaluate_random_walk(env, starts, seed=seed)),
        )
    ]


def _means(curves: dict[str, Any], iterations: np.ndarray) -> list[dict[str, Any]]:
    out = []
    for it in iterations:
        row: dict[str, Any] = {"iteration": int(it)}
        for q in ("procrustes_error", "optimality", "success_rate"):
            v = curves[q][0][:, it]
            row[f"{q}_mean"] = float(v.mean())
            row[f"{q}_sd"] = float(v.std(ddof=1)) if v.size > 1 else 0.0
        row["n_seeds_measured"] = int(curves["procrustes_error"][1][:, it].sum())
        out.append(row)
    return out


def _reference_means(refs: list[dict[str, Any]]) -> dict[str, float]:
    names = dict.fromkeys(r["method"] for r in refs)
    return {
        n: float(np.mean([r["procrustes_error"] for r in refs if r["method"] == n])) for n in names
    }


def _figure(
    curves: dict[str, Any],
    iterations: np.ndarray,
    refs: list[dict[str, Any]],
    n_seeds: int,
    layout: str,
) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 6), dpi=DPI)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.09, top=0.91, hspace=0.12)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    band(top, iterations, curves["procrustes_error"][0], color="tab:red",
         label="sensorimotor embedding (DTW, 2-D)")  # fmt: skip
    styles = {"embodied Isomap 2-D": "tab:blue", "random walk": "0.4"}
    for name, value in _reference_means(refs).items():
        top.axhline(value, color=styles.get(name, "k"), ls="--", lw=1.2,
                    label=f"{name} ({value:.3f})")  # fmt: skip
    top.set_ylabel("Procrustes error")
    top.set_ylim(0, 1.05)
    top.legend(fontsize="small", loc="center left")
    band(bottom, iterations, curves["optimality"][0], color="tab:green",
         label="optimality (SPL)")  # fmt: skip
    band(bottom, iterations, curves["success_rate"][0], color="tab:purple",
         label="share of starts reaching the goal")  # fmt: skip
    bottom.set_ylabel("policy quality")
    bottom.set_xlabel("LSPI policy iteration")
    bottom.set_ylim(-0.03, 1.05)
    bottom.legend(fontsize="small", loc="lower right")
    from matplotlib.ticker import MaxNLocator

    bottom.xaxis.set_major_locator(MaxNLocator(integer=True))
    fig.suptitle(
        f"Figure 1: LSPI on GridWorld-v0 ({layout}), mean ± 1 sd over {n_seeds} seed(s)",
        fontsize="medium",
    )
    return fig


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
