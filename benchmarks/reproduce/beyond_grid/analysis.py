"""beyond-grid's analysis: the claim, the agents and distances compared, verdict, tables, notes."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd, spearman
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary, held_phrase

CLAIM = (
    "Not in the paper, but what its claim implies: the error falls as any learner's policy "
    "improves (here SB3's DQN and PPO, checkpoint by checkpoint); the paper's DTW is one "
    "trajectory distance among others."
)
ALGOS = ("dqn", "ppo")
DISTANCE_NAMES = ("dtw", "dtw-remaining", "goal-aligned")


def _distance_table(distances: list[dict[str, Any]]) -> dict[str, dict[str, list[float]]]:
    out: dict[str, dict[str, list[float]]] = {}
    for r in distances:
        out.setdefault(r["policy"], {}).setdefault(r["distance"], []).append(r["procrustes_error"])
    return out


def _summary(
    checkpoints: list[dict[str, Any]],
    spearman: list[dict[str, Any]],
    distances: list[dict[str, Any]],
    config: ReproduceConfig,
    n_timesteps: int,
    n_starts: int | None,
    layout: str,
) -> Summary:
    train_table, parts, held = _training_table(checkpoints, spearman, config.seeds)
    dist_table, ranking, n_policies = _distances_table(distances)
    word = held_phrase(
        len(held), len(ALGOS), every=f"held for {' and '.join(held)}",
        some=f"held for {', '.join(held)} only",
    )  # fmt: skip
    verdict = (
        f"{word} (final error below the first for every seed and a negative mean rank "
        f"correlation): {'; '.join(parts)}. Trajectory distances, lowest mean error per policy "
        f"({n_policies} policies): {ranking}."
    )
    return Summary(
        title="Beyond the paper: DQN and PPO checkpoints, trajectory distances (GridWorld-v0"
        + ("" if config.layout is None else f", {layout}")
        + ")",
        claim=CLAIM,
        verdict=verdict,
        tables=[train_table, dist_table],
        figures=["beyond-grid.png", "beyond-grid_distances.png"],
        notes=_notes(checkpoints, n_timesteps, n_starts),
    )


def _training_table(
    checkpoints: list[dict[str, Any]], spearman: list[dict[str, Any]], n: int
) -> tuple[str, list[str], list[str]]:
    """Tabulate each agent's errors; return the table, a clause per agent, where it held."""
    algo_rows, parts, held = [], [], []
    for algo in ALGOS:
        mine = [r for r in spearman if r["algo"] == algo]
        rhos = [r["spearman_rho"] for r in mine if r["spearman_rho"] is not None]
        fell = sum(r["final_error"] < r["first_error"] for r in mine)
        negative = sum(rho < 0 for rho in rhos)
        points = [r for r in checkpoints if r["algo"] == algo]
        failing = [r["procrustes_error"] for r in points if r["success_rate"] < 1]
        reaching = [r["procrustes_error"] for r in points if r["success_rate"] == 1]
        algo_rows.append(
            [
                algo.upper(),
                mean_sd([r["first_error"] for r in mine]),
                mean_sd([r["final_error"] for r in mine]),
                mean_sd([r["final_optimality"] for r in mine]),
                f"{fell}/{n}",
                mean_sd(rhos),
                f"{negative}/{len(rhos)}",
                f"{mean_sd(failing)} ({len(failing)})",
                f"{mean_sd(reaching)} ({len(reaching)})",
            ]
        )
        rho_text = f"{mean_sd(rhos)}, negative for {negative}/{len(rhos)} seeds" if rhos else "-"
        if fell == n and rhos and float(np.mean(rhos)) < 0:
            held.append(algo.upper())
        parts.append(
            f"{algo.upper()} ends below its first error for {fell}/{n} seeds "
            f"({mean_sd([r['first_error'] for r in mine])} -> "
            f"{mean_sd([r['final_error'] for r in mine])}), Spearman rho(optimality, error) "
            f"across checkpoints {rho_text}"
        )
    train_table = markdown_table(
        ["agent", "first error", "final error", "final optimality", "final < first",
         "Spearman rho (optimality, error)", "rho < 0",
         "error, some start fails (checkpoints)", "error, all reach the goal (checkpoints)"],
        algo_rows,
    )  # fmt: skip
    return train_table, parts, held


def _distances_table(distances: list[dict[str, Any]]) -> tuple[str, str, int]:
    """Tabulate each policy's error per distance; return it, the ranking and the policy count."""
    table = _distance_table(distances)
    dist_rows, best_count = [], dict.fromkeys(DISTANCE_NAMES, 0)
    for policy, by_distance in table.items():
        means = {d: float(np.mean(by_distance[d])) for d in DISTANCE_NAMES}
        best = min(means, key=means.__getitem__)
        best_count[best] += 1
        quality = [
            r["optimality"] for r in distances if r["policy"] == policy and r["distance"] == "dtw"
        ]
        dist_rows.append(
            [policy, mean_sd(quality), *(mean_sd(by_distance[d]) for d in DISTANCE_NAMES), best]
        )
    dist_table = markdown_table(["policy", "optimality", *DISTANCE_NAMES, "lowest"], dist_rows)
    ranking = ", ".join(f"{d} on {c}" for d, c in best_count.items())
    return dist_table, ranking, len(table)


def _notes(checkpoints: list[dict[str, Any]], n_timesteps: int, n_starts: int | None) -> list[str]:
    """Say the budgets, how rho is computed and pooled, and what the distances are."""
    starts = "all free non-goal cells" if n_starts is None else f"{n_starts} random cells"
    notes = [_failing_note(checkpoints)] if _failing_note(checkpoints) else []
    notes += [
        f"DQN and PPO: the GridWorld-v0 entries of `benchmarks/hyperparams/` with "
        f"n_timesteps {n_timesteps} (the files say 20000; cut to fit the 30-minute budget of "
        "`smembed reproduce all`: the final optimality above shows whether it sufficed); starts: "
        f"{starts}; deterministic greedy actions at evaluation.",
        "Spearman's rho is computed per seed over that seed's checkpoints (SPL against "
        "Procrustes error; a seed whose quality or error never changes has none) and then "
        "averaged. The last two columns pool the checkpoints of all seeds by whether every "
        "start reached the goal: as in Figure 1, a start whose trajectory is capped at 100 "
        "steps dominates DTW, so the error tracks that all-or-nothing event more than the "
        "optimality's gradual rise, and rho (a rank correlation with the gradual measure) is "
        "weaker than the last two columns suggest.",
        "`dtw-remaining` is DTW between remaining-displacement sequences (what is left to "
        "go at each step); `goal-aligned` sums per-step distances with the sequences aligned "
        "at the goal (`embedding/distances.py`). The random walk is one sample per start.",
    ]
    return notes


def _failing_note(checkpoints: list[dict[str, Any]]) -> str:
    """Pooled rank correlation over the checkpoints where some start fails (empty if undefined)."""
    failing = [r for r in checkpoints if r["success_rate"] < 1]
    rho, _ = spearman([r["optimality"] for r in failing], [r["procrustes_error"] for r in failing])
    if rho is None:
        return ""
    text = (
        f"Over the {len(failing)} checkpoints (both agents, all seeds) where some start fails to "
        f"reach the goal, the error {'rises' if rho > 0 else 'falls'} with optimality (pooled "
        f"Spearman rho {rho:+.2f})"
    )
    if rho > 0:
        text += ": the better such a policy, the fewer and the more dominant its capped ones"
    return text + "."
