"""beyond-grid's run: DQN and PPO checkpoints, their rank correlations, the distances compared."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import spearman, write_csv
from smembed.benchmarks.reproduce._grid import (
    evaluation_starts,
    make_env,
    resolve_layout,
    train_lspi,
)
from smembed.benchmarks.reproduce.beyond_grid.analysis import ALGOS, DISTANCE_NAMES, _summary
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary

LSPI_LAYOUTS = ("open", "barrier", "four-rooms", "u-maze")


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Train, measure, correlate, compare distances, draw and summarise (the package docstring)."""
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.beyond_grid.figures import _distance_figure, _training_figure
    from smembed.embedding.figures import save_figure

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
    return _summary(checkpoints, spearman, distances, config, n_timesteps, n_starts, world[0])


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
    from smembed.embedding.callback import checkpoint_every

    n_envs = int(load_hyperparams(algo, "GridWorld-v0").get("n_envs", 1))
    prepared = prepare(
        TrainConfig.quiet(
            tmp, algo=algo, env="GridWorld-v0", seed=seed, n_timesteps=n_timesteps,
            eval_freq=checkpoint_every(n_timesteps, n_envs, n_checkpoints),
            env_kwargs={"layout": list(world[1])}, n_eval_starts=n_starts,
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
