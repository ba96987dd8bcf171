"""Beyond the paper on a continuous maze: gymnasium-robotics' PointMaze UMaze (the maze extra).

The world navigation researchers train on: a ball pushed by 2-D forces through a U-shaped maze
to one goal at an end of the U (``SensorimotorPointMaze-UMaze-v3``,
:func:`embedding.recipes.point_maze`). Per seed, on one set of starts (uniform over the free
cells, at rest; the callback's own draw for that seed):

1. the references, each measured once through the callback
   (:class:`~embedding.callback.SensorimotorEmbeddingCallback`): the waypoint oracle
   (:class:`agents.scripted.WaypointOraclePolicy`, which reads the true state) and the random
   walk;
2. SAC, TD3 and PPO (``benchmarks/hyperparams/{sac,td3,ppo}.yml``, shorter budgets here)
   trained through :func:`benchmarks.train.prepare`, whose callback measures them at evenly
   spaced checkpoints on the same starts;
3. the geometric reference: Isomap (scikit-learn, 10 neighbours) on the true start positions,
   the goal and a dense grid of free positions, whose graph distances follow the free space
   around the walls (:func:`geodesic_reference`). Its 2-D layout is the
   *geodesic layout* (the U unrolled), as Figure 2 compares maps with the walls' geometry.

Each embedding (the paper's DTW over the force sequences, 2-D classical MDS) is scored by the
paper's Procrustes error against the true positions and by the graded error, and by Procrustes
against the geodesic layout; the Spearman correlation of its pairwise distances with the
geodesic and with the straight-line distances says which geometry it keeps.

The verdicts are declared here, before any run (:data:`RECOVERS_SCALE`): the embedding
*recovers the maze* if the oracle's error is below the random walk's in every seed and
``1 - E_oracle / E_random >= 0.5`` on the seeds' mean (the suite's scale: 0 is the random walk,
1 a perfect map), by the paper's error and, separately, by the graded one; it *follows the
walls* if, in every seed, the oracle's embedding is closer (Procrustes) to the geodesic layout
than to the true positions. A learner is competent where its success rate reaches
:data:`COMPETENCE`; one that does not within its budget is reported as such.

Files: ``beyond-maze.png`` (seed 0: the maze with the starts coloured by geodesic distance to
the goal; the geodesic layout; the oracle's, the random walk's and each learner's final embedding
aligned on the true positions); ``beyond-maze.csv`` (policy, seed: the errors, success,
correlations); ``beyond-maze_checkpoints.csv`` (learner, seed, checkpoint);
``beyond-maze_speed.csv`` (rollout steps/s of the measurement against plain stepping, timed in
this run: a line of the output, not a timed benchmark; ``smembed bench maze`` is that).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.benchmarks.common.tables import markdown_table, mean_sd, write_csv
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.train.untrained import Untrained
from smembed.embedding.figures import DPI, save_figure

ENV_ID = "SensorimotorPointMaze-UMaze-v3"
CLAIM = (
    "Not in the paper, but its idea beyond its own worlds: on a continuous-control maze, the "
    "force sequences of a competent controller, compared by DTW, recover the maze's geometry, "
    "and the map bends around the walls as Figure 2's barrier does."
)
ALGOS = ("sac", "td3", "ppo")
#: Training budgets (timesteps) of the full run: what fits a 10-minute share of two CPU cores
#: (SAC and TD3 make a gradient step per env step); ``--quick`` uses :data:`QUICK_BUDGET`.
BUDGETS = {"sac": 5000, "td3": 5000, "ppo": 8192}
QUICK_BUDGET = 300
#: ``--quick`` only: learning starts within the tiny budget, PPO's rollout fits it.
QUICK_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "sac": {"learning_starts": 100},
    "td3": {"learning_starts": 100},
    "ppo": {"n_steps": 64, "batch_size": 64},
}
N_CHECKPOINTS = 2
#: Declared before any run: the oracle recovers the maze when 1 - E_oracle / E_random reaches it.
RECOVERS_SCALE = 0.5
#: A learner's success rate at which it counts as competent (the suite's threshold).
COMPETENCE = 0.9
ISOMAP_NEIGHBORS = 10
#: Spacing (m) of the free-space grid that Isomap's graph runs over beside the starts.
GRID_STEP = 0.1
REFERENCES = ("oracle", "random walk")


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Measure the references and the learners per seed, draw seed 0, summarise."""
    import gymnasium as gym

    from smembed.embedding import recipes  # noqa: F401  (registers ENV_ID)

    n_starts = 12 if config.quick else None  # None: the recipe's 10 per free cell (70)
    budgets = {a: QUICK_BUDGET for a in ALGOS} if config.quick else dict(BUDGETS)
    rows: list[dict[str, Any]] = []
    checkpoints: list[dict[str, Any]] = []
    shown: dict[str, Any] = {}
    env: Any = gym.make(ENV_ID)
    tasks = [(seed, who) for seed in range(config.seeds) for who in (*REFERENCES, *ALGOS)]
    geo: dict[int, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory(prefix="beyond-maze-") as tmp:
        for seed, who in config.progress_bar(tasks, desc="beyond-maze (seeds x policies)"):
            starts = env.unwrapped.evaluation_starts(n_starts, rng=np.random.default_rng(seed))
            if seed not in geo:
                geo[seed] = geodesic_reference(env, starts)
            history: list[dict[str, Any]] = []
            if who in REFERENCES:
                report = _reference(env, who, starts, seed)
            else:
                quick = QUICK_HYPERPARAMS[who] if config.quick else {}
                report, history = _learner(who, seed, budgets[who], n_starts, tmp, quick)
            assert report is not None and np.allclose(report.poses, starts)
            rows.append(_row(who, seed, report, geo[seed], history))
            checkpoints += [{"policy": who, "seed": seed, **_keep(r)} for r in history]
            if seed == 0:
                shown[who] = report
    write_csv(out / "beyond-maze.csv", rows)
    write_csv(out / "beyond-maze_checkpoints.csv", checkpoints)
    speed = rollout_speed(env, n_starts)
    write_csv(out / "beyond-maze_speed.csv", speed)
    save_figure(_figure(env, shown, geo[0]), out / "beyond-maze.png", palette=True)
    return _summary(rows, checkpoints, speed, config, budgets, n_starts)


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
    """Measure the oracle or the random walk once through the callback, on ``starts``."""
    from stable_baselines3.common.logger import Logger

    from smembed.agents.scripted import WaypointOraclePolicy
    from smembed.embedding.callback import SensorimotorEmbeddingCallback
    from smembed.embedding.rollouts import RandomPolicy

    policy: Any = (
        WaypointOraclePolicy(env) if who == "oracle" else RandomPolicy(env.action_space, seed=seed)
    )
    cb: Any = SensorimotorEmbeddingCallback(env, starts=starts, seed=seed, log_figures=False)
    cb.init_callback(Untrained(policy, Logger(None, [])))
    cb.checkpoint()
    return cb.last_report


def _learner(
    algo: str, seed: int, budget: int, n_starts: int | None, tmp: str, hyperparams: dict[str, Any]
) -> tuple[Any, list[dict[str, Any]]]:
    """Train ``algo`` with ``smembed train``'s code; its callback measures the checkpoints."""
    from smembed.benchmarks.train import TrainConfig, load_hyperparams, prepare

    n_envs = int(load_hyperparams(algo, ENV_ID).get("n_envs", 1))
    run = prepare(
        TrainConfig(
            algo=algo, env=ENV_ID, seed=seed, n_timesteps=budget, hyperparams=dict(hyperparams),
            eval_freq=max(1, budget // (N_CHECKPOINTS * n_envs)), n_eval_starts=n_starts,
            tensorboard_log=None, log_folder=tmp, figures=False, verbose=0,
        )
    )  # fmt: skip
    result = run.train()
    return run.embedding_callback.last_report, result["history"]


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
def rollout_speed(env: Any, n_starts: int | None) -> list[dict[str, Any]]:
    """Steps/s of the measurement's rollouts (random walk, oracle) and of plain stepping.

    Timed in this run, so it reads what the machine gave the run (one repeat, no locks): a line
    of the output. ``smembed bench maze`` is the benchmark of record.
    """
    import gymnasium as gym

    from smembed.agents.scripted import WaypointOraclePolicy
    from smembed.benchmarks.common.timing import plain_rate, rollout_rate
    from smembed.embedding.recipes import POINT_MAZES
    from smembed.embedding.rollouts import RandomPolicy

    starts = env.unwrapped.evaluation_starts(n_starts, rng=np.random.default_rng(0))
    plain_env = gym.make(POINT_MAZES[ENV_ID][0], continuing_task=False)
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


# -- the figure ----------------------------------------------------------------------------------
def _draw_maze(ax: Any, env: Any) -> None:
    from matplotlib.patches import Rectangle

    task = env.unwrapped.env
    maze = task.env.unwrapped.maze
    s = task.scaling
    for r, c in np.argwhere(task.walls):
        x, y = maze.cell_rowcol_to_xy(np.array([r, c]))
        ax.add_patch(Rectangle((x - s / 2, y - s / 2), s, s, color="0.75", zorder=0))
    ax.plot(*task.goal, marker="*", color="gold", markersize=14, markeredgecolor="k", zorder=5)
    h, w = task.walls.shape
    ax.set_xlim(-w * s / 2, w * s / 2)
    ax.set_ylim(-h * s / 2, h * s / 2)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def _figure(env: Any, shown: dict[str, Any], geo: dict[str, Any]) -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from smembed.embedding import procrustes
    from smembed.embedding.figures import draw_embedding

    names = [n for n in (*REFERENCES, *ALGOS) if n in shown]
    fig, axes = plt.subplots(1, 2 + len(names), figsize=(3.0 * (2 + len(names)), 3.3), dpi=DPI)
    starts = shown[names[0]].poses
    colour = geo["to_goal"]
    _draw_maze(axes[0], env)
    axes[0].scatter(*starts.T, c=colour, cmap="viridis", s=14, zorder=3)
    axes[0].set_title("starts: geodesic distance to the goal", fontsize=8)
    layout = procrustes(starts, geo["layout"]).aligned
    axes[1].scatter(*np.asarray(layout).T, c=colour, cmap="viridis", s=14)
    axes[1].set_aspect("equal")
    unrolled = procrustes(starts, geo["layout"]).error
    axes[1].set_title(f"geodesic layout (Isomap)\nerror vs positions {unrolled:.2f}", fontsize=8)
    for ax, name in zip(axes[2:], names, strict=True):
        report = shown[name]
        _draw_maze(ax, env)
        draw_embedding(ax, report.poses, report.aligned_points, colors=colour, sizes=(6, 14))
        ax.set_title(
            f"{name}: error {report.procrustes_error:.2f}, success {report.success_rate:.0%}",
            fontsize=8,
        )
        legend = ax.get_legend()
        if legend is not None:
            legend.remove()
    fig.suptitle(f"{ENV_ID}: DTW over forces, 2-D MDS, aligned on the true positions (seed 0)")
    fig.tight_layout()
    return fig


# -- the summary ---------------------------------------------------------------------------------
def _mean(rows: list[dict[str, Any]], who: str, key: str) -> float:
    vals = [r[key] for r in rows if r["policy"] == who and r[key] is not None]
    return float(np.mean(vals)) if vals else float("nan")


def verdicts(rows: list[dict[str, Any]]) -> dict[str, bool]:
    """Compute the declared verdicts (module docstring) from the per-seed rows."""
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


def _summary(
    rows: list[dict[str, Any]],
    checkpoints: list[dict[str, Any]],
    speed: list[dict[str, Any]],
    config: ReproduceConfig,
    budgets: dict[str, int],
    n_starts: int | None,
) -> Summary:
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
    table = markdown_table(
        [
            "policy", "success", "error (paper's)", "1 - E/E_random", "graded error",
            "error vs geodesic layout", "rho geodesic", "rho straight-line",
            f"competent (success >= {COMPETENCE:g})",
        ],
        table_rows,
    )  # fmt: skip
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
        f"{config.seeds} seed(s); {n_starts or 70} starts per seed (uniform over the free cells, "
        "at rest), the same for every policy of a seed; learners measured at "
        f"{N_CHECKPOINTS} evenly spaced checkpoints plus the start and the end.",
        "Learners that did not reach the competence threshold within their budget are counted "
        "in the last column, not hidden: their geometry is that of a policy that does not yet "
        "reach the goal.",
        "Rollout speed, timed inside this run (the machine's load included; `smembed bench maze` "
        "is the benchmark of record):\n\n" + speed_table,
    ]
    return Summary(
        title="Beyond the paper: PointMaze UMaze (gymnasium-robotics, MuJoCo)",
        claim=CLAIM,
        verdict=verdict,
        tables=[table],
        figures=["beyond-maze.png"],
        notes=notes,
    )
