"""Beyond the paper on a continuous maze: gymnasium-robotics' PointMaze (the maze extra).

The world navigation researchers train on: a ball pushed by 2-D forces through a maze to one
goal (:func:`embedding.recipes.point_maze`). The maze is ``--layout`` (:func:`resolve_maze`):
``umaze`` (the default: ``SensorimotorPointMaze-UMaze-v3``, the goal at an end of the U),
``medium`` (``SensorimotorPointMaze-Medium-v3``), or the path of a text file of rows in the
GridWorld layout format (``#`` wall, ``.`` free, ``G`` goal; :func:`envs.layouts.parse_layout`
checks it), which becomes the ``maze_map`` of ``SensorimotorPointMaze-UMaze-v3`` (a wall border
added if the rows have none), its ``goal_cell`` the ``G``, and its step limit
:data:`STEPS_PER_CELL` per cell of the longest shortest path (at least the UMaze's 300). Per
seed, on one set of starts (uniform over the free cells, at rest; the callback's own draw for
that seed):

1. the references, each measured once through the callback
   (:class:`~embedding.callback.SensorimotorEmbeddingCallback`): the waypoint oracle
   (:class:`agents.scripted.WaypointOraclePolicy`, which reads the true state) and the random
   walk;
2. SAC, TD3 and PPO trained through :func:`benchmarks.train.prepare` with the entry of
   ``benchmarks/hyperparams/{sac,td3,ppo}.yml`` for the env id, its ``n_timesteps`` the budget
   (the geometry suite's; read when the run starts, a made-up maze takes the UMaze id's), whose
   callback measures them at :data:`N_CHECKPOINTS` evenly spaced checkpoints on the same starts;
   ``--quick``: :data:`QUICK_BUDGET` steps and :data:`QUICK_HYPERPARAMS`;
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

Files (in ``results/beyond-maze``, or ``results/beyond-maze--<layout>`` off the default; every
CSV row names its ``world``): ``beyond-maze.png`` (seed 0; top row: the maze to scale with the
starts coloured by geodesic distance to the goal, the geodesic layout, the oracle's and the random
walk's embeddings; bottom row: each learner's final embedding; embeddings aligned on the true
positions, each panel's error in its title); ``beyond-maze.csv`` (policy, seed: the errors,
success, correlations); ``beyond-maze_checkpoints.csv`` (learner, seed, checkpoint);
``beyond-maze_speed.csv`` (rollout steps/s of the measurement against plain stepping, timed in
this run: a line of the output, not a timed benchmark; ``smembed bench maze`` is that).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.benchmarks.common.tables import markdown_table, mean_sd, write_csv
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.train.untrained import Untrained
from smembed.embedding.figures import DPI, save_figure

#: ``--layout`` names: gymnasium-robotics' mazes, by the recipe ids.
MAZES = {"umaze": "SensorimotorPointMaze-UMaze-v3", "medium": "SensorimotorPointMaze-Medium-v3"}
DEFAULT_MAZE = "umaze"
#: A made-up maze is a ``maze_map`` of this id (its hyperparameter entries train the learners).
CUSTOM_ID = MAZES["umaze"]
#: A made-up maze's step limit per cell of its longest shortest path to the goal (the oracle
#: takes about 20 steps per cell), at least :data:`MIN_TIME_LIMIT` (the UMaze's).
STEPS_PER_CELL = 50
MIN_TIME_LIMIT = 300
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
N_CHECKPOINTS = 2
#: Declared before any run: the oracle recovers the maze when 1 - E_oracle / E_random reaches it.
RECOVERS_SCALE = 0.5
#: A learner's success rate at which it counts as competent (the suite's threshold).
COMPETENCE = 0.9
ISOMAP_NEIGHBORS = 10
#: Spacing (m) of the free-space grid that Isomap's graph runs over beside the starts.
GRID_STEP = 0.1
REFERENCES = ("oracle", "random walk")


# -- the world -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Maze:
    """The maze measured: a recipe id and the ``gym.make`` keyword arguments that set it."""

    name: str
    """``umaze``, ``medium`` or a layout file's stem (the results folder's suffix)."""
    env_id: str
    """The recipe id that ``gym.make`` and the hyperparameter files know."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """A made-up maze's ``maze_map``, ``goal_cell`` and ``time_limit``; empty for a named one."""

    @property
    def label(self) -> str:
        """How titles, summaries and CSVs name the world."""
        if not self.env_kwargs:
            return self.env_id
        rows, cols = np.shape(self.env_kwargs["maze_map"])
        return f"{self.name}: a made-up {rows}x{cols} maze_map of {self.env_id}"

    def make(self) -> Any:
        """``gym.make`` the recipe on this maze."""
        import gymnasium as gym

        from smembed.embedding import recipes  # noqa: F401  (registers the ids)

        return gym.make(self.env_id, **self.env_kwargs)


def resolve_maze(spec: str | None) -> Maze:
    """Resolve ``--layout``: ``umaze`` (None), ``medium``, or the path of a file of rows.

    A file holds one row per line (``#`` wall, ``.`` free, ``G`` goal; blank lines ignored),
    checked by :func:`envs.layouts.parse_layout` with the 4 moves between cells (one goal, known
    characters, a start besides the goal, every free cell connected to the goal). Walls become 1
    and free cells 0 of gymnasium-robotics' ``maze_map``, framed by a wall border unless the
    rows' outer ring is all wall; the ``G`` is the recipe's ``goal_cell``.

    Raises
    ------
    ValueError
        Naming ``--layout``, what it must be and what it got.
    """
    from smembed.benchmarks.reproduce._grid import resolve_layout
    from smembed.envs.grid_world import MOVES
    from smembed.envs.layouts import bfs_distances, parse_layout, transitions

    text = DEFAULT_MAZE if spec is None else str(spec)
    if text in MAZES:
        return Maze(text, MAZES[text])
    if not Path(text).is_file():
        raise ValueError(
            f"--layout must be one of {sorted(MAZES)} or the path of a file of rows "
            f"('#' wall, '.' free, 'G' goal) for beyond-maze; got {text!r}."
        )
    name, rows = resolve_layout(text)  # checked there; its errors name --layout
    free, goal = parse_layout(list(rows), MOVES[:4])
    walls = ~free
    framed = walls[0].all() and walls[-1].all() and walls[:, 0].all() and walls[:, -1].all()
    if not framed:
        walls = np.pad(walls, 1, constant_values=True)
        goal = (goal[0] + 1, goal[1] + 1)
    cells, next_state = transitions(~walls, MOVES[:4])
    goal_state = int(np.flatnonzero((cells == goal).all(axis=1))[0])
    longest = int(bfs_distances(next_state, goal_state).max())
    return Maze(
        name,
        CUSTOM_ID,
        {
            "maze_map": walls.astype(int).tolist(),
            "goal_cell": goal,
            "time_limit": max(MIN_TIME_LIMIT, STEPS_PER_CELL * (longest + 1)),
        },
    )


# -- the run -------------------------------------------------------------------------------------
def run(config: ReproduceConfig, out: Path) -> Summary:
    """Measure the references and the learners per seed, draw seed 0, summarise."""
    maze = resolve_maze(config.layout)
    n_starts = 12 if config.quick else None  # None: the recipe's 10 per free cell
    rows: list[dict[str, Any]] = []
    checkpoints: list[dict[str, Any]] = []
    shown: dict[str, Any] = {}
    budgets: dict[str, int] = {}
    env: Any = maze.make()
    tasks = [(seed, who) for seed in range(config.seeds) for who in (*REFERENCES, *ALGOS)]
    geo: dict[int, dict[str, Any]] = {}
    world = {"world": maze.label}
    with tempfile.TemporaryDirectory(prefix="beyond-maze-") as tmp:
        for seed, who in config.progress_bar(tasks, desc="beyond-maze (seeds x policies)"):
            starts = env.unwrapped.evaluation_starts(n_starts, rng=np.random.default_rng(seed))
            if seed not in geo:
                geo[seed] = geodesic_reference(env, starts)
            history: list[dict[str, Any]] = []
            if who in REFERENCES:
                report = _reference(env, who, starts, seed)
            else:
                report, history, budgets[who] = _learner(
                    who, seed, maze, config.quick, n_starts, tmp
                )
            assert report is not None and np.allclose(report.poses, starts)
            rows.append({**world, **_row(who, seed, report, geo[seed], history)})
            checkpoints += [{**world, "policy": who, "seed": seed, **_keep(r)} for r in history]
            if seed == 0:
                shown[who] = report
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


def learner_config(
    algo: str, seed: int, maze: Maze, quick: bool, n_starts: int | None, tmp: str
) -> tuple[Any, int]:
    """Return ``smembed train``'s config for ``algo`` on ``maze`` and its budget.

    The budget and hyperparameters are the hyperparameter file's entry for the env id, read
    now by :func:`benchmarks.train.resolve` (``--quick``: :data:`QUICK_BUDGET` and
    :data:`QUICK_HYPERPARAMS` over it); the checkpoints are :data:`N_CHECKPOINTS` evenly spaced.
    """
    from smembed.benchmarks.train import TrainConfig, resolve

    config = TrainConfig(
        algo=algo, env=maze.env_id, env_kwargs=dict(maze.env_kwargs), seed=seed,
        n_timesteps=QUICK_BUDGET if quick else None,
        hyperparams=dict(QUICK_HYPERPARAMS[algo]) if quick else {},
        n_eval_starts=n_starts, tensorboard_log=None, log_folder=tmp, figures=False, verbose=0,
    )  # fmt: skip
    settings = resolve(config)
    every = max(1, settings.n_timesteps // (N_CHECKPOINTS * settings.n_envs))
    return replace(config, eval_freq=every), settings.n_timesteps


def _learner(
    algo: str, seed: int, maze: Maze, quick: bool, n_starts: int | None, tmp: str
) -> tuple[Any, list[dict[str, Any]], int]:
    """Train ``algo`` with ``smembed train``'s code; its callback measures the checkpoints.

    Returns the last report, the checkpoints and the timesteps trained (PPO's last rollout may
    run past the budget).
    """
    from smembed.benchmarks.train import prepare

    config, _ = learner_config(algo, seed, maze, quick, n_starts, tmp)
    run = prepare(config)
    result = run.train()
    return run.embedding_callback.last_report, result["history"], int(run.model.num_timesteps)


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

    starts = env.unwrapped.evaluation_starts(n_starts, rng=np.random.default_rng(0))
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


# -- the figure ----------------------------------------------------------------------------------
def _draw_maze(ax: Any, env: Any, ticks: bool = False) -> None:
    """Draw the maze's walls to scale (grey squares of the cell size) and the goal (a star)."""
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
    if ticks:  # metres, so that the panel reads to scale
        ax.tick_params(labelsize=7)
    else:
        ax.set_xticks([])
        ax.set_yticks([])


def _figure(
    env: Any, maze: Maze, shown: dict[str, Any], geo: dict[str, Any], budgets: dict[str, int]
) -> Any:
    """Two rows: the maze, the geodesic layout and the references; below, the learners."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from smembed.embedding import procrustes
    from smembed.embedding.figures import draw_embedding

    task = env.unwrapped.env
    h, w = task.walls.shape
    side = 3.0  # inches per panel, the maze's aspect kept
    fig, axes = plt.subplots(
        2, 4, figsize=(4 * side, 2 * side * max(0.6, h / w) + 1.0), dpi=DPI, squeeze=False
    )
    starts = next(iter(shown.values())).poses
    colour = geo["to_goal"]
    _draw_maze(axes[0, 0], env, ticks=True)
    axes[0, 0].scatter(*starts.T, c=colour, cmap="viridis", s=14, zorder=3)
    axes[0, 0].set_title(
        f"maze (m), {len(starts)} starts\ncolour: geodesic distance to goal", fontsize=9
    )
    fit = procrustes(starts, geo["layout"])
    _draw_maze(axes[0, 1], env)
    axes[0, 1].scatter(*np.asarray(fit.aligned).T, c=colour, cmap="viridis", s=14, zorder=3)
    axes[0, 1].set_title(f"geodesic layout (Isomap)\nerror vs positions {fit.error:.2f}")
    panels = [(axes[0, 2], "oracle"), (axes[0, 3], "random walk")]
    panels += [(axes[1, i], a) for i, a in enumerate(ALGOS)]
    for ax, name in panels:
        if name not in shown:
            ax.set_axis_off()
            continue
        report = shown[name]
        _draw_maze(ax, env)
        draw_embedding(ax, report.poses, report.aligned_points, colors=colour, sizes=(6, 14))
        legend = ax.get_legend()
        if legend is not None:
            legend.remove()
        head = name if name in REFERENCES else f"{name.upper()} ({budgets[name]:,} steps)"
        title = f"{head}\nerror {report.procrustes_error:.2f}, success {report.success_rate:.0%}"
        if name in ALGOS and report.success_rate < COMPETENCE:
            title += f"\nnot competent (success < {COMPETENCE:.0%})"
            ax.set_title(title, color="firebrick")
        else:
            ax.set_title(title)
    axes[1, 3].set_axis_off()
    axes[1, 3].text(
        0.0, 0.5,
        "Each embedding: DTW over the force\nsequences, 2-D classical MDS,\n"
        "aligned (Procrustes) on the true\npositions; error: the paper's.\n"
        "Grey: walls, to scale. Star: goal.",
        transform=axes[1, 3].transAxes, va="center", fontsize=8,
    )  # fmt: skip
    for ax in axes.flat:
        ax.title.set_fontsize(9)
    fig.suptitle(f"beyond-maze on {maze.label}, seed 0", fontsize=10)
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
        f"{N_CHECKPOINTS} evenly spaced checkpoints plus the start and the end.",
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
