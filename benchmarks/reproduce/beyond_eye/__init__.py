"""``beyond-eye``: SB3 agents over training on RovingEye, and trajectory-distance variants.

1. The agents of ``table1`` (PPO with the 16 moves; PPO with one continuous jump), trained by
   ``smembed train``'s code: Procrustes error and mean score at every checkpoint of the
   embedding callback, and the Spearman rank correlation between them across checkpoints.
2. The paper's DTW against the other trajectory distances of :mod:`embedding.distances`
   (``dtw-remaining``, ``goal-aligned``) on the same multi-step policies and starts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd, spearman, write_csv
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary

CLAIM = (
    "(Beyond the paper.) As a learning agent's policy improves, the error of its embedding "
    "falls; the paper's DTW is one choice of trajectory distance among several."
)
DISTANCES = ("dtw", "dtw-remaining", "goal-aligned")
#: Multi-step policies whose trajectories the distances compare.
POLICIES = (_eye.GRADIENT, _eye.EPSILON, _eye.HAND_CODED, "PPO (16 moves)")
TAKES_IMAGE = True
SHARED_WORK = EyeWork


def _checkpoint_rows(runs: list[Any]) -> list[dict[str, Any]]:
    rows = []
    for run in runs:
        for r in run.history:
            rows.append(
                {
                    "agent": run.label,
                    "env": run.env_id,
                    "seed": run.seed,
                    "checkpoint": r["checkpoint"],
                    "timesteps": r["timesteps"],
                    "procrustes_error": r["procrustes_error"],
                    "error_reached": r.get("error_reached"),
                    "mean_score": r["mean_score"],
                    "success_rate": r["success_rate"],
                    "mean_length": r["mean_length"],
                }
            )
    return rows


def _spearman_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for agent in dict.fromkeys(r["agent"] for r in rows):
        mine = [r for r in rows if r["agent"] == agent]
        for seed in [*sorted({r["seed"] for r in mine}), "pooled"]:
            sel = mine if seed == "pooled" else [r for r in mine if r["seed"] == seed]
            rho, n = spearman([r["mean_score"] for r in sel], [r["procrustes_error"] for r in sel])
            out.append({"agent": agent, "seed": seed, "spearman": rho, "n_checkpoints": n})
    return out


def _distance_rows(config: ReproduceConfig, work: EyeWork) -> list[dict[str, Any]]:
    from smembed.agents import EpsilonGradientPolicy, GradientPolicy, HandCodedOraclePolicy
    from smembed.embedding import evaluate
    from smembed.envs import PoseObservation

    b = work.budget
    eye, _ = work.make_envs()
    rows = []
    for seed in config.progress_bar(range(config.seeds), desc="beyond-eye distances"):
        starts = work.evaluation_starts(seed)
        cases: dict[str, tuple[Any, Any, dict[str, Any]]] = {
            _eye.GRADIENT: (GradientPolicy(eye), eye, {}),
            _eye.EPSILON: (
                EpsilonGradientPolicy(eye, seed=seed),
                eye,
                {"n_samples": b.epsilon_samples, "deterministic": False, "seed": seed},
            ),
            _eye.HAND_CODED: (HandCodedOraclePolicy(eye), PoseObservation(eye), {}),
            "PPO (16 moves)": (work.agent_run("PPO (16 moves)", seed).model, eye, {}),
        }
        for name, (policy, env, kwargs) in cases.items():
            for distance in DISTANCES:
                r = evaluate(policy, env, starts, distance=distance, **kwargs)
                rows.append(
                    {
                        "policy": name,
                        "distance": distance,
                        "seed": seed,
                        "procrustes_error": r.procrustes_error,
                        "error_reached": _eye.reached_error(r),
                        "mean_score": r.mean_score,
                        "success_rate": r.success_rate,
                    }
                )
    return rows


def _curves_figure(rows: list[dict[str, Any]], spear: list[dict[str, Any]], out: Path) -> str:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    agents = list(dict.fromkeys(r["agent"] for r in rows))
    fig = Figure(figsize=(5.2 * len(agents), 7.2), dpi=DPI)
    fig.subplots_adjust(left=0.08, right=0.92, bottom=0.08, top=0.93, hspace=0.38, wspace=0.42)
    axes = np.asarray(fig.subplots(2, len(agents), squeeze=False))
    for j, agent in enumerate(agents):
        mine = [r for r in rows if r["agent"] == agent]
        seeds = sorted({r["seed"] for r in mine})
        top, bottom = axes[0, j], axes[1, j]
        twin = top.twinx()
        for s in seeds:
            sel = [r for r in mine if r["seed"] == s]
            t = [r["timesteps"] for r in sel]
            kw = {"alpha": 0.8, "lw": 1.0, "marker": "o", "ms": 2.5}
            top.plot(
                t,
                [r["procrustes_error"] for r in sel],
                color="tab:red",
                label="Procrustes error" if s == seeds[0] else None,
                **kw,
            )
            reached = [np.nan if r["error_reached"] is None else r["error_reached"] for r in sel]
            if not np.all(np.isnan(reached)) and mine[0]["env"] == "RovingEye-v0":
                top.plot(
                    t,
                    reached,
                    color="tab:orange",
                    ls=":",
                    alpha=0.8,
                    lw=1.0,
                    label="error, starts that reached the goal" if s == seeds[0] else None,
                )
            twin.plot(
                t,
                [r["mean_score"] for r in sel],
                color="tab:blue",
                alpha=0.5,
                lw=1.0,
                label="mean score" if s == seeds[0] else None,
            )
            bottom.scatter(
                [r["mean_score"] for r in sel],
                [r["procrustes_error"] for r in sel],
                s=12,
                alpha=0.8,
                label=f"seed {s}",
            )
        pooled = next(x for x in spear if x["agent"] == agent and x["seed"] == "pooled")
        rho = "undefined" if pooled["spearman"] is None else f"{pooled['spearman']:.2f}"
        top.set_title(f"{agent} ({mine[0]['env']})", fontsize="medium")
        top.set_xlabel("timesteps")
        top.set_ylabel("Procrustes error", color="tab:red")
        top.set_ylim(-0.02, 1.02)
        twin.set_ylabel("mean score", color="tab:blue")
        lines = top.get_legend_handles_labels()
        more = twin.get_legend_handles_labels()
        top.legend(lines[0] + more[0], lines[1] + more[1], fontsize="x-small", loc="center right")
        bottom.set_xlabel("mean score")
        bottom.set_ylabel("Procrustes error")
        bottom.set_ylim(-0.02, 1.02)
        bottom.set_title(f"one point per checkpoint; Spearman (pooled) {rho}", fontsize="small")
        bottom.legend(fontsize="x-small", ncol=2)
    name = "beyond-eye.png"
    save_figure(fig, out / name, palette=True)
    return name


def _distances_figure(rows: list[dict[str, Any]], out: Path) -> str:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    fig = Figure(figsize=(8, 4), dpi=DPI)
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.14, top=0.9)
    ax = fig.add_subplot()
    width = 0.8 / len(DISTANCES)
    x = np.arange(len(POLICIES))
    for k, distance in enumerate(DISTANCES):
        vals = [
            [r["procrustes_error"] for r in rows if r["policy"] == p and r["distance"] == distance]
            for p in POLICIES
        ]
        mean = [np.mean(v) for v in vals]
        sd = [np.std(v, ddof=1) if len(v) > 1 else 0.0 for v in vals]
        label = f"{distance} (the paper's)" if distance == "dtw" else distance
        ax.bar(
            x + (k - (len(DISTANCES) - 1) / 2) * width, mean, width, yerr=sd, capsize=3, label=label
        )
    ax.set_xticks(x, POLICIES, fontsize="small")
    ax.set_ylabel("Procrustes error (mean ± sd over seeds)")
    ax.set_title("RovingEye-v0: trajectory distances on the same policies", fontsize="medium")
    ax.legend(fontsize="small")
    name = "beyond-eye_distances.png"
    save_figure(fig, out / name, palette=True)
    return name


def run(config: ReproduceConfig, out: Path, work: EyeWork | None = None) -> Summary:
    """Train (or reuse) the agents, compare the distances; write CSVs, figures and tables."""
    work = EyeWork(config) if work is None else work
    b = work.budget
    jobs = [(label, seed) for seed in range(config.seeds) for label in _eye.AGENTS]
    reused = all(work.is_trained(label, seed) for label, seed in jobs)
    runs = [
        work.agent_run(label, seed)
        for label, seed in config.progress_bar(jobs, desc="beyond-eye agents")
    ]
    rows = _checkpoint_rows(runs)
    spear = _spearman_rows(rows)
    dist = _distance_rows(config, work)
    write_csv(out / "beyond-eye_checkpoints.csv", rows)
    write_csv(out / "beyond-eye_spearman.csv", spear)
    write_csv(out / "beyond-eye_distances.csv", dist)
    figures = [_curves_figure(rows, spear, out), _distances_figure(dist, out)]

    agents = list(_eye.AGENTS)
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
    table_agents = markdown_table(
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
    table_dist = markdown_table(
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
    return Summary(
        title=f"Beyond the paper: SB3 agents on RovingEye ({work.world}), and trajectory distances",
        claim=CLAIM,
        verdict=_verdict(spear, dist, agents),
        tables=[table_agents, table_dist],
        figures=figures,
        notes=[
            f"Training: {sum(r.wall_time for r in runs):.0f} s for the {len(runs)} agents"
            + (
                " (trained by `table1` earlier in this process, as in `smembed reproduce all`; "
                "run alone, this command trains them itself)."
                if reused
                else "."
            ),
            "Agents as in `table1` (`benchmarks/hyperparams/ppo.yml`, budgets there); the "
            "embedding callback measures the deterministic policy on the seed's "
            f"{b.n_starts} evaluation starts at the start, 10 times during training and at the "
            "end.",
            "Spearman: rank correlation between mean score and Procrustes error across one "
            "agent's checkpoints (negative: the error falls as the score rises); 'pooled' ranks "
            "all seeds' checkpoints together.",
            "'starts that reached the goal': the same distances re-embedded without the starts "
            "whose trajectory did not reach the goal (ballistic agents: not applicable).",
            "`dtw-remaining`: DTW over the displacement still to go at each step; "
            "`goal-aligned`: sequences aligned at the goal, per-step Euclidean distances summed "
            "(`embedding.distances`).",
        ],
    )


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
