"""beyond-maze's analysis: the claim, the verdicts declared before any run, the tables, notes."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd
from smembed.benchmarks.reproduce._maze import Maze
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary

CLAIM = (
    "Not in the paper, but its idea beyond its own worlds: on a continuous-control maze, the "
    "force sequences of a competent controller, compared by DTW, recover the maze's geometry, "
    "and the map bends around the walls as Figure 2's barrier does."
)
ALGOS = ("sac", "td3", "ppo")
#: ``--quick``'s budget (timesteps) for every learner; a full run takes the hyperparameter
#: file's ``n_timesteps`` for the env id.
QUICK_BUDGET = 300
#: ``--quick`` only: learning starts within the tiny budget, PPO's rollout fits it.
QUICK_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "sac": {"learning_starts": 100},
    "td3": {"learning_starts": 100},
    "ppo": {"n_steps": 64, "batch_size": 64},
}
#: Checkpoints of a learner's training (besides the start and the end), fewer than the
#: library's :data:`~smembed.embedding.callback.N_CHECKPOINTS`: a maze checkpoint measures
#: hundreds of long continuous-control rollouts.
LEARNER_CHECKPOINTS = 2
#: Declared before any run: the oracle recovers the maze when 1 - E_oracle / E_random reaches it.
RECOVERS_SCALE = 0.5
#: The day the verdicts against the null models were declared, before any run with them.
DECLARED = "2026-12-23"
#: Pose echoes (:class:`~smembed.embedding.nulls.PoseEchoPolicy`) per seed, draw ``d`` seeded
#: ``1000 * seed + d`` (``results/null-models/``'s seeds).
ECHO_DRAWS = 3
#: The declared verdicts, as the summary states them (the package docstring).
VERDICT_TEXT = {
    "recovers vs nulls": (
        "Recovers the maze better than any null model (declared {date}: in every seed, the "
        "oracle and every learner competent at its end below the strongest null, each "
        "learner's untrained policy and {echoes} pose echoes on the same starts)"
    ),
    "recovers vs random": (
        "Recovers the maze better than the random walk (declared before: the oracle below the "
        "random walk in every seed and 1 - E/E_random >= {scale:g})"
    ),
    "walls vs nulls": (
        "Follows the walls better than any null model (declared {date}: in every seed, the "
        "oracle's map closer to the geodesic layout than to the true positions, and closer to "
        "it than every null model's)"
    ),
}
#: Said where a null model is at or below the oracle (no "recovers the maze" drawn there).
CANNOT_CREDIT = (
    "A null model embeds the maze at least as well as the oracle in {k}/{n} seed(s) by {what}: "
    "on this world that measure cannot credit knowledge of the maze, and no 'recovers the maze' "
    "is drawn from it."
)
#: A learner's success rate at which it counts as competent (the suite's threshold).
COMPETENCE = 0.9
REFERENCES = ("oracle", "random walk")


def _mean(rows: list[dict[str, Any]], who: str, key: str) -> float:
    vals = [r[key] for r in rows if r["policy"] == who and r[key] is not None]
    return float(np.mean(vals)) if vals else float("nan")


def verdicts(rows: list[dict[str, Any]]) -> dict[str, bool]:
    """Compute the declared verdicts (the package docstring) from the per-seed rows."""
    out = {}
    for key in ("procrustes_error", "graded_error"):
        by_seed = {
            r["seed"]: r[key] for r in rows if r["policy"] == "oracle" and r[key] is not None
        }
        walk = {
            r["seed"]: r[key] for r in rows if r["policy"] == "random walk" and r[key] is not None
        }
        seeds = sorted(by_seed.keys() & walk.keys())
        below = bool(seeds) and all(by_seed[s] < walk[s] for s in seeds)
        scale = 1 - np.mean([by_seed[s] for s in seeds]) / np.mean([walk[s] for s in seeds])
        out[f"recovers ({key})"] = below and bool(scale >= RECOVERS_SCALE)
    oracle = [r for r in rows if r["policy"] == "oracle"]
    out["follows the walls"] = bool(oracle) and all(
        r["error_vs_geodesic"] < r["procrustes_error"] for r in oracle
    )
    return out


def _results_table(rows: list[dict[str, Any]], budgets: dict[str, int]) -> str:
    """Return the summary's table: a line per policy, the mean ± sd over its seeds."""
    table_rows = []
    walk_mean = {k: _mean(rows, "random walk", k) for k in ("procrustes_error", "graded_error")}
    for who in (*REFERENCES, *ALGOS):
        mine = [r for r in rows if r["policy"] == who]
        if not mine:
            continue

        def ms(key: str, mine: list[dict[str, Any]] = mine) -> str:
            vals = [float(r[key]) for r in mine if r[key] is not None]
            return mean_sd(vals) if vals else "-"

        scale = 1 - _mean(rows, who, "procrustes_error") / walk_mean["procrustes_error"]
        competent = sum(r["competent_at"] is not None for r in mine)
        table_rows.append(
            [
                who if who in REFERENCES else f"{who.upper()} ({budgets[who]:,} steps)",
                ms("success_rate"),
                ms("procrustes_error"),
                f"{scale:.2f}",
                ms("graded_error"),
                ms("error_vs_geodesic"),
                ms("spearman_geodesic"),
                ms("spearman_euclidean"),
                "-" if who in REFERENCES else f"{competent}/{len(mine)}",
            ]
        )
    return markdown_table(
        [
            "policy", "success", "error (paper's)", "1 - E/E_random", "graded error",
            "error vs geodesic layout", "rho geodesic", "rho straight-line",
            f"competent (success >= {COMPETENCE:g})",
        ],
        table_rows,
    )  # fmt: skip


def _summary(
    rows: list[dict[str, Any]],
    checkpoints: list[dict[str, Any]],
    speed: list[dict[str, Any]],
    config: ReproduceConfig,
    maze: Maze,
    budgets: dict[str, int],
    n_starts: int,
) -> Summary:
    table = _results_table(rows, budgets)
    speed_table = markdown_table(
        ["rollout", "steps", "measurement steps/s", "plain env steps/s", "gap"],
        [
            [r["rollout"], f"{r['steps']:,}", f"{r['ours_steps_per_s']:,.0f}",
             f"{r['plain_steps_per_s']:,.0f}", f"{r['gap']:.2f}x"]
            for r in speed
        ],
    )  # fmt: skip
    v = verdicts(rows)
    said = {True: "yes", False: "no"}
    verdict = (
        f"Recovers the maze (declared: the oracle below the random walk in every seed and "
        f"1 - E/E_random >= {RECOVERS_SCALE:g}): paper's error "
        f"{said[v['recovers (procrustes_error)']]}, "
        f"graded {said[v['recovers (graded_error)']]}. Follows the walls (declared: the oracle's "
        f"map closer to the geodesic layout than to the true positions in every seed): "
        f"{said[v['follows the walls']]}."
    )
    notes = [
        f"World: {maze.label}"
        + (
            f"; goal cell {tuple(maze.env_kwargs['goal_cell'])}, step limit "
            f"{maze.env_kwargs['time_limit']}."
            if maze.env_kwargs
            else "."
        ),
        _budget_note(maze, budgets, config.quick),
        f"{config.seeds} seed(s); {n_starts} starts per seed (uniform over the free cells, "
        "at rest), the same for every policy of a seed; learners measured at "
        f"{LEARNER_CHECKPOINTS} evenly spaced checkpoints plus the start and the end.",
        "Learners that did not reach the competence threshold within their budget are counted "
        "in the last column, not hidden: their geometry is that of a policy that does not yet "
        "reach the goal.",
        "Rollout speed, timed inside this run (the machine's load included; `smembed bench maze` "
        "is the benchmark of record):\n\n" + speed_table,
    ]
    return Summary(
        title=f"Beyond the paper: PointMaze {_short(maze)} (gymnasium-robotics, MuJoCo)",
        claim=CLAIM,
        verdict=verdict,
        tables=[table],
        figures=["beyond-maze.png"],
        notes=notes,
    )


def _short(maze: Maze) -> str:
    """Name the maze for the title: ``UMaze``, ``Medium`` or the made-up maze's."""
    return {"umaze": "UMaze", "medium": "Medium"}.get(maze.name, f"{maze.name} (made up)")


def _budget_note(maze: Maze, budgets: dict[str, int], quick: bool) -> str:
    """Say each learner's budget as run and where it came from."""
    ran = ", ".join(f"{a.upper()} {budgets[a]:,}" for a in ALGOS if a in budgets)
    if quick:
        return f"Learner budgets as run: {ran} timesteps (`--quick`, with {QUICK_HYPERPARAMS})."
    files = ", ".join(f"`benchmarks/hyperparams/{a}.yml`" for a in ALGOS)
    return (
        f"Learner budgets as run: {ran} timesteps: `n_timesteps` of the entry for "
        f"{maze.env_id} in {files} (the geometry suite's budgets), with that entry's "
        "hyperparameters."
    )
