"""Beyond the paper on GridWorld-v0: DQN and PPO checkpoints, and the trajectory distances.

1. DQN and PPO (``benchmarks/hyperparams/{dqn,ppo}.yml``, a shorter budget) train on the default
   ``open`` layout (``--layout``: that world instead) through
   :func:`benchmarks.train.prepare`, whose
   :class:`~embedding.callback.SensorimotorEmbeddingCallback` measures the embedding (paper's
   DTW, 2-D) at evenly spaced checkpoints. Per seed, the Spearman rank correlation between
   policy quality (optimality, SPL) and Procrustes error across the checkpoints says whether a
   better policy gave a better map (negative: it did).
2. The trajectory distances of :data:`embedding.distances.DISTANCES` (``dtw``, the paper's;
   ``dtw-remaining``; ``goal-aligned``) on the same policies: LSPI at its fixed point on four
   layouts (``--layout``: that one), the final DQN and PPO policies, and a random walk.

Files: ``beyond-grid.png`` (error and quality against timesteps; error against quality),
``beyond-grid_distances.png``; ``beyond-grid_checkpoints.csv`` (algo, seed, checkpoint),
``beyond-grid_spearman.csv`` (algo, seed), ``beyond-grid_distances.csv`` (policy, layout,
seed, distance).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd, spearman, write_csv
from smembed.benchmarks.reproduce._grid import (
    band,
    evaluation_starts,
    make_env,
    resolve_layout,
    train_lspi,
)
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.embedding.figures import DPI, save_figure

CLAIM = (
    "Not in the paper, but what its claim implies: the error falls as any learner's policy "
    "improves (here SB3's DQN and PPO, checkpoint by checkpoint); the paper's DTW is one "
    "trajectory distance among others."
)
ALGOS = ("dqn", "ppo")
DISTANCE_NAMES = ("dtw", "dtw-remaining", "goal-aligned")
LSPI_LAYOUTS = ("open", "barrier", "four-rooms", "u-maze")
COLORS = {"dqn": "tab:orange", "ppo": "tab:blue"}


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Train, measure, correlate, compare distances, draw and summarise (module docstring)."""
    n_timesteps = 1024 if config.quick else 12_000
    n_checkpoints = 4 if config.quick else 20
    n_starts = 30 if config.quick else None
    checkpoints: list[dict[str, Any]] = []
    finals: dict[tuple[str, int], Any] = {}
    world = _world(config)
    if n_starts is not None and n_starts >= len(make_env(world[1]).unwrapped.evaluation_starts()):
        n_starts = None  # a small world: all of its starts
    tasks = [(algo, seed) for algo in ALGOS for seed in range(config.seeds)]
    with tempfile.TemporaryDirectory() as tmp:
        bar = config.progress_bar(tasks, desc="beyond-grid (DQN/PPO seeds)")
        for algo, seed in bar:
            history, model = _train(algo, seed, n_timesteps, n_checkpoints, n_starts, tmp, world)
            finals[algo, seed] = model
            for row in history:
                checkpoints.append(
                    {
                        "algo": algo,
                        "seed": seed,
                        "checkpoint": row["checkpoint"],
                        "timesteps": row["timesteps"],
                        "procrustes_error": row["procrustes_error"],
                        "optimality": row["optimality"],
                        "success_rate": row["success_rate"],
                        "mean_length": row["mean_length"],
                    }
                )
    write_csv(out / "beyond-grid_checkpoints.csv", checkpoints)
    spearman = _spearman(checkpoints, config.seeds)
    write_csv(out / "beyond-grid_spearman.csv", spearman)
    distances = _distances(finals, config, n_starts)
    write_csv(out / "beyond-grid_distances.csv", distances)
    save_figure(
        _training_figure(checkpoints, config.seeds, world[0]), out / "beyond-grid.png", palette=True
    )
    save_figure(
        _distance_figure(distances, config.seeds), out / "beyond-grid_distances.png", palette=True
    )
    return _summary(checkpoints, spearman, distances, config, n_timesteps, n_starts)


def _world(config: ReproduceConfig) -> tuple[str, tuple[str, ...]]:
    """Return the layout DQN and PPO train on: ``open``, or ``--layout`` (name, rows)."""
    return resolve_layout(config.layout or "open")


def _train(
    algo: str,
    seed: int,
    n_timesteps: int,
    n_checkpoints: int,
    n_starts: int | None,
    tmp: str,
    world: tuple[str, tuple[str, ...]],
) -> tuple[list[dict[str, Any]], Any]:
    from smembed.benchmarks.train import TrainConfig, load_hyperparams, prepare

    n_envs = int(load_hyperparams(algo, "GridWorld-v0").get("n_envs", 1))
    every = max(1, n_timesteps // (n_checkpoints * n_envs))  # callback calls = vec-env steps
    prepared = prepare(
        TrainConfig(
            algo=algo, env="GridWorld-v0", seed=seed, n_timesteps=n_timesteps, eval_freq=every,
            env_kwargs={"layout": list(world[1])}, n_eval_starts=n_starts, tensorboard_log=None,
            log_folder=tmp, figures=False, verbose=0,
        )
    )  # fmt: skip
    result = prepared.train()
    return result["history"], prepared.model


def _spearman(checkpoints: list[dict[str, Any]], n_seeds: int) -> list[dict[str, Any]]:
    rows = []
    for algo in ALGOS:
        for seed in range(n_seeds):
            mine = [r for r in checkpoints if r["algo"] == algo and r["seed"] == seed]
            quality = np.array([r["optimality"] for r in mine], dtype=float)
            error = np.array([r["procrustes_error"] for r in mine], dtype=float)
            rho, _ = spearman(quality.tolist(), error.tolist())
            rows.append(
                {
                    "algo": algo,
                    "seed": seed,
                    "n_checkpoints": len(mine),
                    "spearman_rho": rho,
                    "first_error": float(error[0]),
                    "final_error": float(error[-1]),
                    "final_optimality": float(quality[-1]),
                }
            )
    return rows


def _distances(
    finals: dict[tuple[str, int], Any], config: ReproduceConfig, n_starts: int | None
) -> list[dict[str, Any]]:
    from smembed.embedding import evaluate, evaluate_random_walk

    n_samples = 4000 if config.quick else None
    rows: list[dict[str, Any]] = []
    name, rows_ = _world(config)
    worlds: dict[str, Any] = {n: n for n in LSPI_LAYOUTS} if config.layout is None else {}
    worlds[name] = rows_  # make_env takes a layout name or its rows
    lspi = LSPI_LAYOUTS if config.layout is None else (name,)
    tasks: list[tuple[str, str, int]] = [
        *((f"LSPI ({layout})", layout, s) for layout in lspi for s in range(config.seeds)),
        *((f"{algo.upper()} (final)", name, s) for algo in ALGOS for s in range(config.seeds)),
        *(("random walk", name, s) for s in range(config.seeds)),
    ]
    for policy_name, layout, seed in config.progress_bar(tasks, desc="beyond-grid (distances)"):
        env = make_env(worlds[layout])
        starts = evaluation_starts(env, n_starts, seed)
        policy: Any = None
        if policy_name.startswith("LSPI"):
            policy = train_lspi(env, seed, n_samples)
        elif policy_name.endswith("(final)"):
            policy = finals[policy_name.split()[0].lower(), seed]
        for distance in DISTANCE_NAMES:
            if policy is None:
                report = evaluate_random_walk(env, starts, seed=seed, distance=distance)
            else:
                report = evaluate(policy, env, starts, seed=seed, distance=distance)
            rows.append(
                {
                    "policy": policy_name,
                    "layout": layout,
                    "seed": seed,
                    "distance": distance,
                    "procrustes_error": report.procrustes_error,
                    "optimality": report.optimality,
                    "success_rate": report.success_rate,
                }
            )
    return rows


def _curves(checkpoints: list[dict[str, Any]], algo: str, n_seeds: int) -> dict[str, Any]:
    per_seed = [
        [r for r in checkpoints if r["algo"] == algo and r["seed"] == s] for s in range(n_seeds)
    ]
    length = min(len(h) for h in per_seed)  # every seed has the same checkpoint steps
    return {
        "timesteps": np.array([r["timesteps"] for r in per_seed[0][:length]]),
        **{
            q: np.array([[r[q] for r in h[:length]] for h in per_seed], dtype=float)
            for q in ("procrustes_error", "optimality")
        },
    }


def _training_figure(checkpoints: list[dict[str, Any]], n_seeds: int, layout: str) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 4), dpi=DPI)
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.13, top=0.85, wspace=0.42)
    axes = fig.subplots(1, len(ALGOS) + 1)
    for ax, algo in zip(axes, ALGOS, strict=False):
        c = _curves(checkpoints, algo, n_seeds)
        band(ax, c["timesteps"], c["procrustes_error"], color="tab:red", label="Procrustes error")
        ax.set_ylabel("Procrustes error", color="tab:red")
        ax.set_ylim(-0.03, 1.05)
        twin = ax.twinx()
        band(twin, c["timesteps"], c["optimality"], color="tab:green", label="optimality (SPL)")
        twin.set_ylabel("optimality (SPL)", color="tab:green")
        twin.set_ylim(-0.03, 1.05)
        ax.set_xlabel("timesteps")
        ax.set_title(f"{algo.upper()}: mean ± 1 sd over {n_seeds} seed(s)", fontsize="medium")
    scatter = axes[-1]
    for algo in ALGOS:
        mine = [r for r in checkpoints if r["algo"] == algo]
        scatter.scatter(
            [r["optimality"] for r in mine], [r["procrustes_error"] for r in mine],
            s=14, alpha=0.7, color=COLORS[algo], label=algo.upper(),
        )  # fmt: skip
    scatter.set_xlabel("optimality (SPL)")
    scatter.set_ylabel("Procrustes error")
    scatter.set_xlim(-0.03, 1.05)
    scatter.set_ylim(0, 1.05)
    scatter.set_title("every checkpoint of every seed", fontsize="medium")
    scatter.legend(fontsize="small")
    fig.suptitle(
        f"Beyond the paper: SB3 agents on GridWorld-v0 ({layout}), sensorimotor embedding "
        "(DTW, 2-D) at each checkpoint",
        fontsize="medium",
    )
    return fig


def _distance_table(distances: list[dict[str, Any]]) -> dict[str, dict[str, list[float]]]:
    out: dict[str, dict[str, list[float]]] = {}
    for r in distances:
        out.setdefault(r["policy"], {}).setdefault(r["distance"], []).append(r["procrustes_error"])
    return out


def _distance_figure(distances: list[dict[str, Any]], n_seeds: int) -> Any:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import grouped_bars

    table = _distance_table(distances)
    policies = list(table)
    fig = Figure(figsize=(10, 4), dpi=DPI)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.2, top=0.88)
    ax = fig.add_subplot()
    grouped_bars(ax, policies, {d: [table[p][d] for p in policies] for d in DISTANCE_NAMES})
    ax.set_xticks(ax.get_xticks(), policies, rotation=20, ha="right", fontsize="small")
    ax.set_ylabel("Procrustes error")
    ax.set_ylim(0, 1.05)
    ax.legend(title="trajectory distance", fontsize="small")
    ax.set_title(
        f"Trajectory distances on the same policies (mean ± 1 sd over {n_seeds} seed(s))",
        fontsize="medium",
    )
    return fig


def _summary(
    checkpoints: list[dict[str, Any]],
    spearman: list[dict[str, Any]],
    distances: list[dict[str, Any]],
    config: ReproduceConfig,
    n_timesteps: int,
    n_starts: int | None,
) -> Summary:
    n = config.seeds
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
    if len(held) == len(ALGOS):
        word = f"held for {' and '.join(held)}"
    elif held:
        word = f"held for {', '.join(held)} only"
    else:
        word = "did not hold"
    verdict = (
        f"{word} (final error below the first for every seed and a negative mean rank "
        f"correlation): {'; '.join(parts)}. Trajectory distances, lowest mean error per policy "
        f"({len(table)} policies): {ranking}."
    )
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
    return Summary(
        title="Beyond the paper: DQN and PPO checkpoints, trajectory distances (GridWorld-v0"
        + ("" if config.layout is None else f", {_world(config)[0]}")
        + ")",
        claim=CLAIM,
        verdict=verdict,
        tables=[train_table, dist_table],
        figures=["beyond-grid.png", "beyond-grid_distances.png"],
        notes=notes,
    )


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
