"""beyond-eye's run: the agents' checkpoints, their rank correlations, the distances compared."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from smembed.benchmarks.common.tables import spearman, write_csv
from smembed.benchmarks.reproduce import _eye
from smembed.benchmarks.reproduce._eye import EyeWork
from smembed.benchmarks.reproduce.beyond_eye.analysis import DISTANCES, _summary
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary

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


def run(config: ReproduceConfig, out: Path, work: EyeWork | None = None) -> Summary:
    """Train (or reuse) the agents, compare the distances; write CSVs, figures and tables."""
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.beyond_eye.figures import _curves_figure, _distances_figure

    work = EyeWork(config) if work is None else work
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
    return _summary(work, runs, reused, rows, spear, dist, figures)
