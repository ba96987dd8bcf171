"""beyond-eye's analysis: the claim, the distances and policies compared, verdict and tables."""

from __future__ import annotations

from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import Summary

CLAIM = (
    "(Beyond the paper.) As a learning agent's policy improves, the error of its embedding "
    "falls; the paper's DTW is one choice of trajectory distance among several."
)
DISTANCES = ("dtw", "dtw-remaining", "goal-aligned")
#: Multi-step policies whose trajectories the distances compare.
POLICIES = (_eye.GRADIENT, _eye.EPSILON, _eye.HAND_CODED, "PPO (16 moves)")


def _agents_table(
    rows: list[dict[str, Any]], spear: list[dict[str, Any]], agents: list[str]
) -> str:
    """Tabulate each agent's first and last checkpoint and its rank correlations."""
    first_last = []
    for agent in agents:
        mine = [r for r in rows if r["agent"] == agent]
        seeds = sorted({r["seed"] for r in mine})
        first = [next(r for r in mine if r["seed"] == s) for s in seeds]
        last = [[r for r in mine if r["seed"] == s][-1] for s in seeds]
        per_seed = [x["spearman"] for x in spear if x["agent"] == agent and x["seed"] != "pooled"]
        pooled = next(x["spearman"] for x in spear if x["agent"] == agent and x["seed"] == "pooled")
        first_last.append(
            [
                agent,
                f"{last[0]['timesteps']:,}",
                mean_sd([r["mean_score"] for r in first]),
                mean_sd([r["mean_score"] for r in last]),
                mean_sd([r["procrustes_error"] for r in first]),
                mean_sd([r["procrustes_error"] for r in last]),
                mean_sd([r["error_reached"] for r in last]),
                mean_sd(per_seed),
                pooled,
            ]
        )
    return markdown_table(
        [
            "agent",
            "timesteps",
            "score, first checkpoint",
            "score, last",
            "error, first",
            "error, last",
            "error, last, starts that reached the goal",
            "Spearman (score, error) per seed",
            "Spearman pooled",
        ],
        first_last,
    )


def _distances_table(dist: list[dict[str, Any]]) -> str:
    """Tabulate each policy's error per trajectory distance (all starts, and reached ones)."""
    return markdown_table(
        [
            "policy",
            *(f"{d} error" for d in DISTANCES),
            *(f"{d} error, starts that reached the goal" for d in DISTANCES),
        ],
        [
            [
                p,
                *(
                    mean_sd(
                        [
                            r["procrustes_error"]
                            for r in dist
                            if r["policy"] == p and r["distance"] == d
                        ]
                    )
                    for d in DISTANCES
                ),
                *(
                    mean_sd(
                        [
                            r["error_reached"]
                            for r in dist
                            if r["policy"] == p and r["distance"] == d
                        ]
                    )
                    for d in DISTANCES
                ),
            ]
            for p in POLICIES
        ],
    )


def _notes(runs: list[Any], reused: bool, n_starts: int) -> list[str]:
    """Say the training time, the agents and how the columns are computed."""
    return [
        f"Training: {sum(r.wall_time for r in runs):.0f} s for the {len(runs)} agents"
        + (
            " (trained by `table1` earlier in this process, as in `smembed reproduce all`; "
            "run alone, this command trains them itself)."
            if reused
            else "."
        ),
        "Agents as in `table1` (`benchmarks/hyperparams/ppo.yml`, budgets there); the "
        "embedding callback measures the deterministic policy on the seed's "
        f"{n_starts} evaluation starts at the start, 10 times during training and at the "
        "end.",
        "Spearman: rank correlation between mean score and Procrustes error across one "
        "agent's checkpoints (negative: the error falls as the score rises); 'pooled' ranks "
        "all seeds' checkpoints together.",
        "'starts that reached the goal': the same distances re-embedded without the starts "
        "whose trajectory did not reach the goal (ballistic agents: not applicable).",
        "`dtw-remaining`: DTW over the displacement still to go at each step; "
        "`goal-aligned`: sequences aligned at the goal, per-step Euclidean distances summed "
        "(`embedding.distances`).",
    ]


def _verdict(spear: list[dict[str, Any]], dist: list[dict[str, Any]], agents: list[str]) -> str:
    held: list[str] = []
    failed: list[str] = []
    for agent in agents:
        rho = next(x["spearman"] for x in spear if x["agent"] == agent and x["seed"] == "pooled")
        per_seed = [x["spearman"] for x in spear if x["agent"] == agent and x["seed"] != "pooled"]
        neg = sum(1 for r in per_seed if r is not None and r < 0)
        if rho is None:
            failed.append(f"{agent} (rank correlation undefined)")
            continue
        text = f"{agent} (Spearman {rho:.2f} pooled, negative in {neg}/{len(per_seed)} seeds)"
        (held if rho < 0 else failed).append(text)
    out = []
    if held:
        out.append("Across checkpoints the error fell as the score rose for " + ", ".join(held))
    if failed:
        out.append("it did not for " + ", ".join(failed))
    best = []
    for p in POLICIES:
        means = {
            d: float(
                np.mean(
                    [r["procrustes_error"] for r in dist if r["policy"] == p and r["distance"] == d]
                )
            )
            for d in DISTANCES
        }
        lowest = min(means, key=means.__getitem__)
        best.append(f"{p}: {lowest} ({means[lowest]:.3f}; DTW {means['dtw']:.3f})")
    return "; ".join(out) + ". Lowest-error distance per policy: " + ", ".join(best) + "."


def _summary(
    work: EyeWork,
    runs: list[Any],
    reused: bool,
    rows: list[dict[str, Any]],
    spear: list[dict[str, Any]],
    dist: list[dict[str, Any]],
    figures: list[str],
) -> Summary:
    """Return the summary: the verdict, the agents' and the distances' tables, the notes."""
    agents = list(_eye.AGENTS)
    return Summary(
        title=f"Beyond the paper: SB3 agents on RovingEye ({work.world}), and trajectory distances",
        claim=CLAIM,
        verdict=_verdict(spear, dist, agents),
        tables=[_agents_table(rows, spear, agents), _distances_table(dist)],
        figures=figures,
        notes=_notes(runs, reused, work.budget.n_starts),
    )
