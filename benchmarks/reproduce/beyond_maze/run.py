"""beyond-maze's run: the references and the learners per seed, the geodesic reference, speed."""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.benchmarks.common.tables import write_csv
from smembed.benchmarks.reproduce._maze import Maze, resolve_maze
from smembed.benchmarks.reproduce.beyond_maze.analysis import (
    ALGOS,
    COMPETENCE,
    ECHOES,
    LEARNER_CHECKPOINTS,
    QUICK_BUDGET,
    QUICK_HYPERPARAMS,
    REFERENCES,
    _summary,
    kind_of,
)
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.train.untrained import Untrained
from smembed.embedding.protocol import draw_starts

ISOMAP_NEIGHBORS = 10
#: Spacing (m) of the free-space grid that Isomap's graph runs over beside the starts.
GRID_STEP = 0.1


# -- the run -------------------------------------------------------------------------------------
def run(config: ReproduceConfig, out: Path) -> Summary:
    """Measure the references, the null models and the learners per seed, draw seed 0, summarise.

    A learner's checkpoint 0 (its network before any update) is its untrained null model, a row
    ``untrained <algo>`` of its own.
    """
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.beyond_maze.figures import _figure
    from smembed.embedding.figures import save_figure

    maze = resolve_maze(config.layout)
    n_starts = 12 if config.quick else None  # None: the recipe's 10 per free cell
    rows: list[dict[str, Any]] = []
    checkpoints: list[dict[str, Any]] = []
    shown: dict[str, Any] = {}
    budgets: dict[str, int] = {}
    env: Any = maze.make()
    policies = (*REFERENCES, *ECHOES, *ALGOS)
    tasks = [(seed, who) for seed in range(config.seeds) for who in policies]
    geo: dict[int, dict[str, Any]] = {}
    world = {"world": maze.label}
    with tempfile.TemporaryDirectory(prefix="beyond-maze-") as tmp:
        for seed, who in config.progress_bar(tasks, desc="beyond-maze (seeds x policies)"):
            starts = draw_starts(env, n_starts, seed)
            if seed not in geo:
                geo[seed] = geodesic_reference(env, starts)
            history: list[dict[str, Any]] = []
            measured = {}
            if who not in ALGOS:
                measured[who] = _reference(env, who, starts, seed)
            else:
                measured[who], untrained, history, budgets[who] = _learner(
                    who, seed, maze, config.quick, n_starts, tmp
                )
                measured[f"untrained {who}"] = untrained
            for name, report in measured.items():
                assert report is not None and np.allclose(report.poses, starts), name
                mine = history if name == who else []
                rows.append({**world, **_row(name, seed, report, geo[seed], mine)})
                if seed == 0:
                    shown[name] = report
            checkpoints += [{**world, "policy": who, "seed": seed, **_keep(r)} for r in history]
    write_csv(out / "beyond-maze.csv", rows)
    write_csv(out / "beyond-maze_checkpoints.csv", checkpoints)
    speed = [{**world, **r} for r in rollout_speed(env, maze, n_starts)]
    write_csv(out / "beyond-maze_speed.csv", speed)
    fig = _figure(env, maze, shown, geo[0], budgets)
    save_figure(fig, out / "beyond-maze.png", palette=True)
    n = len(geo[0]["to_goal"])
    return _summary(rows, checkpoints, speed, config, maze, budgets, n)


# -- the geometric reference ---------------------------------------------------------------------
def geodesic_reference(env: Any, starts: npt.NDArray[np.float64]) -> dict[str, Any]:
    """Isomap on the true positions: the geodesic layout and distances of the starts.

    Isomap (scikit-learn, :data:`ISOMAP_NEIGHBORS` neighbours) runs on the starts, the goal and a
    grid of positions the ball can occupy (every :data:`GRID_STEP` m over the free cells), so
    that its neighbour graph is dense enough never to join two points across a wall (1 m thick,
    1.2 m between ball positions on either side): its graph distances follow the free space.

    Returns ``layout`` (n, 2), ``distances`` (n, n) along the graph, ``to_goal`` (n,) and the
    straight-line ``euclidean`` distances (n, n) of the starts.
    """
    from scipy.spatial.distance import pdist, squareform
    from sklearn.manifold import Isomap

    task = env.unwrapped.env
    h, w = task.walls.shape
    u = np.arange(-w / 2 + GRID_STEP / 2, w / 2, GRID_STEP) * task.scaling
    v = np.arange(-h / 2 + GRID_STEP / 2, h / 2, GRID_STEP) * task.scaling
    grid = np.stack(np.meshgrid(u, v), -1).reshape(-1, 2)
    grid = grid[task.admissible(grid)]
    points = np.vstack([starts, task.goal, grid])
    iso = Isomap(n_neighbors=ISOMAP_NEIGHBORS, n_components=2).fit(points)
    graph = iso.dist_matrix_
    n = len(starts)
    if not np.all(np.isfinite(graph[: n + 1, : n + 1])):
        raise ValueError("the Isomap neighbour graph of the maze is not connected.")
    return {
        "layout": iso.embedding_[:n],
        "distances": graph[:n, :n],
        "to_goal": graph[n, :n],
        "euclidean": squareform(pdist(starts)),
    }


def _reference(env: Any, who: str, starts: npt.NDArray[np.float64], seed: int) -> Any:
    """Measure the oracle, the random walk or a pose echo once through the callback.

    ``pose echo <d>`` is :class:`~smembed.embedding.nulls.PoseEchoPolicy` seeded
    ``1000 * seed + d``.
    """
    from stable_baselines3.common.logger import Logger

    from smembed.agents.scripted import WaypointOraclePolicy
    from smembed.embedding.callback import SensorimotorEmbeddingCallback
    from smembed.embedding.nulls import PoseEchoPolicy
    from smembed.embedding.rollouts import RandomPolicy

    policy: Any
    if who == "oracle":
        policy = WaypointOraclePolicy(env)
    elif who == "random walk":
        policy = RandomPolicy(env.action_space, seed=seed)
    elif who.startswith("pose echo "):
        draw = int(who.rsplit(" ", 1)[1])
        policy = PoseEchoPolicy(env.observation_space, env.action_space, seed=1000 * seed + draw)
    else:
        raise ValueError(f"who must be a reference or 'pose echo <d>'; got {who!r}.")
    cb: Any = SensorimotorEmbeddingCallback(env, starts=starts, seed=seed, log_figures=False)
    cb.init_callback(Untrained(policy, Logger(None, [])))
    cb.checkpoint()
    return cb.last_report


def learner_config(
    algo: str, seed: int, maze: Maze, quick: bool, n_starts: int | None, tmp: str
) -> tuple[Any, int]:
    """Return ``smembed train``'s config for ``algo`` on ``maze`` and its budget.

    The budget and hyperparameters are the hyperparameter file's entry for the env id, read
    now by :func:`benchmarks.train.resolve` (``--quick``: :data:`QUICK_BUDGET` and
    :data:`QUICK_HYPERPARAMS` over it); the checkpoints are :data:`LEARNER_CHECKPOINTS` evenly
    spaced.
    """
    from smembed.benchmarks.train import TrainConfig, resolve
    from smembed.embedding.callback import checkpoint_every

    config = TrainConfig.quiet(
        tmp, algo=algo, env=maze.env_id, env_kwargs=dict(maze.env_kwargs), seed=seed,
        n_timesteps=QUICK_BUDGET if quick else None,
        hyperparams=dict(QUICK_HYPERPARAMS[algo]) if quick else {},
        n_eval_starts=n_starts,
    )  # fmt: skip
    settings = resolve(config)
    every = checkpoint_every(settings.n_timesteps, settings.n_envs, LEARNER_CHECKPOINTS)
    return replace(config, eval_freq=every), settings.n_timesteps


def _learner(
    algo: str, seed: int, maze: Maze, quick: bool, n_starts: int | None, tmp: str
) -> tuple[Any, Any, list[dict[str, Any]], int]:
    """Train ``algo`` with ``smembed train``'s code; its callback measures the checkpoints.

    Returns the last report, the report of checkpoint 0 (the untrained network, measured at
    training start before any update), the checkpoints and the timesteps trained (PPO's last
    rollout may run past the budget).
    """
    from smembed.benchmarks.train import prepare

    config, _ = learner_config(algo, seed, maze, quick, n_starts, tmp)
    run = prepare(config)
    first = _first_report(run.embedding_callback)
    run.callbacks.append(first)  # after the embedding callback: its start checkpoint is taken
    result = run.train()
    if first.report is None:
        raise RuntimeError(f"{algo} (seed {seed}): no checkpoint was measured at timestep 0.")
    report = run.embedding_callback.last_report
    return report, first.report, result["history"], int(run.model.num_timesteps)


def _first_report(embedding_cb: Any) -> Any:
    """Return an SB3 callback that keeps ``embedding_cb``'s checkpoint at timestep 0.

    Listed after ``embedding_cb``, its training start comes after the embedding callback's,
    which measures the untrained network there (``eval_at_start``); ``report`` is that report.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class FirstReport(BaseCallback):
        report: Any = None

        def _on_training_start(self) -> None:
            last = embedding_cb.last_checkpoint
            if last is not None and last.step == 0:
                self.report = last.report

        def _on_step(self) -> bool:
            return True

    return FirstReport()


KEPT = ("timesteps", "procrustes_error", "graded_error", "success_rate", "mean_length")


def _keep(row: dict[str, Any]) -> dict[str, Any]:
    return {k: row.get(k) for k in KEPT}


def _row(
    who: str, seed: int, report: Any, geo: dict[str, Any], history: list[dict[str, Any]]
) -> dict[str, Any]:
    from scipy.spatial.distance import pdist
    from scipy.stats import spearmanr

    from smembed.embedding import procrustes

    points = np.asarray(report.points)
    emb = pdist(points)
    iu = np.triu_indices(len(points), 1)
    competent = [r["timesteps"] for r in history if (r.get("success_rate") or 0) >= COMPETENCE]
    return {
        "policy": who,
        "kind": kind_of(who),
        "seed": seed,
        "timesteps": history[-1]["timesteps"] if history else 0,
        "success_rate": report.success_rate,
        "procrustes_error": report.procrustes_error,
        "graded_error": report.graded_error,
        "error_vs_geodesic": procrustes(geo["layout"], points).error,
        "spearman_geodesic": float(spearmanr(emb, geo["distances"][iu]).statistic),
        "spearman_euclidean": float(spearmanr(emb, geo["euclidean"][iu]).statistic),
        "competent_at": competent[0] if competent else None,
    }


# -- the rollouts' speed -------------------------------------------------------------------------
def rollout_speed(env: Any, maze: Maze, n_starts: int | None) -> list[dict[str, Any]]:
    """Steps/s of the measurement's rollouts (random walk, oracle) and of plain stepping.

    Timed in this run, so it reads what the machine gave the run (one repeat, no locks): a line
    of the output. ``smembed bench maze`` is the benchmark of record.
    """
    import gymnasium as gym

    from smembed.agents.scripted import WaypointOraclePolicy
    from smembed.benchmarks.common.timing import plain_rate, rollout_rate
    from smembed.embedding.recipes import POINT_MAZES
    from smembed.embedding.rollouts import RandomPolicy

    starts = draw_starts(env, n_starts, 0)
    kwargs = {k: v for k, v in maze.env_kwargs.items() if k == "maze_map"}
    plain_env = gym.make(POINT_MAZES[maze.env_id][0], continuing_task=False, **kwargs)
    rows = []
    for name, policy in (
        ("random walk", RandomPolicy(env.action_space, seed=0)),
        ("waypoint oracle", WaypointOraclePolicy(env)),
    ):
        ours, steps = rollout_rate(policy, env, starts, repeats=1)
        plain = plain_rate(plain_env, steps, repeats=1)
        rows.append(
            {"rollout": name, "steps": steps, "ours_steps_per_s": ours,
             "plain_steps_per_s": plain, "gap": plain / ours}
        )  # fmt: skip
    return rows
