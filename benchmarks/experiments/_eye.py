"""What the RovingEye experiments (``table1``, ``scree``, ``figure6``, ``beyond-eye``) share.

Per seed: the evaluation starts (sampled in the largest region of attraction, the same for every
method), the paper's methods measured on them, and SB3 agents trained with ``smembed train``'s
own code and hyperparameter files. Trained agents and measured methods are memoised in this
process, so ``smembed reproduce all`` trains each agent once for ``table1`` and ``beyond-eye``,
while each command run alone computes everything it needs.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.benchmarks.reproduce import ReproduceConfig

__all__ = [
    "AGENTS",
    "BALLISTIC_FIT",
    "BALLISTIC_OTHER",
    "EPSILON",
    "GRADIENT",
    "HAND_CODED",
    "PAPER_METHODS",
    "SENSOR_MDS",
    "AgentRun",
    "Budget",
    "agent_run",
    "budget",
    "draw_embedding",
    "is_trained",
    "make_envs",
    "method_reports",
    "reached_error",
    "spearman",
]

SENSOR_MDS = "MDS (sensor)"
GRADIENT = "gradient"
EPSILON = "epsilon-gradient"
HAND_CODED = "hand-coded (oracle)"
BALLISTIC_FIT = "ballistic (fit on these starts)"
BALLISTIC_OTHER = "ballistic (fit on other starts)"
#: Table I's methods, in the paper's order; the ballistic one is fit on the evaluation starts,
#: as the paper's stochastic estimation presumably was (its text does not say).
PAPER_METHODS = (SENSOR_MDS, GRADIENT, EPSILON, HAND_CODED, BALLISTIC_FIT)
SCRIPTED_METHODS = (*PAPER_METHODS, BALLISTIC_OTHER)

#: SB3 agents: label -> (algorithm, env id). Hyperparameters and budgets are those of
#: ``benchmarks/hyperparams/<algo>.yml``, as ``smembed train`` uses them.
AGENTS: dict[str, tuple[str, str]] = {
    "PPO (16 moves)": ("ppo", "RovingEye-v0"),
    "PPO (ballistic)": ("ppo", "RovingEyeBallistic-v0"),
}


@dataclass(frozen=True)
class Budget:
    """Sizes of a run (``--quick`` shrinks them; the files and columns stay the same)."""

    n_starts: int
    """Evaluation starts per seed."""
    epsilon_samples: int
    """Epsilon-gradient trajectories per start (the best is embedded)."""
    quick: bool

    @property
    def ballistic_kwargs(self) -> dict[str, int]:
        """``BallisticPolicy`` search sizes (its defaults; quick: a quarter of the episodes)."""
        return {"n_samples": 32, "n_iterations": 4} if self.quick else {}

    @property
    def checkpoints(self) -> int | None:
        """Checkpoints during training (None: ``smembed train``'s 10; quick: 2)."""
        return 2 if self.quick else None

    def agent_overrides(self, algo: str, env_id: str) -> tuple[int | None, dict[str, Any]]:
        """Timesteps (None: the hyperparameter file's) and hyperparameter overrides."""
        if not self.quick:
            return None, {}
        if env_id == "RovingEyeBallistic-v0":
            return 512, {"n_envs": 8, "n_steps": 16, "batch_size": 64}
        return 1024, {"n_envs": 8, "n_steps": 32, "batch_size": 128}


def budget(config: ReproduceConfig) -> Budget:
    """Return the budget of ``config`` (100 starts and 10 samples; quick: 30 and 3)."""
    if config.quick:
        return Budget(n_starts=30, epsilon_samples=3, quick=True)
    return Budget(n_starts=100, epsilon_samples=10, quick=False)


def make_envs() -> tuple[Any, Any]:
    """``RovingEye-v0`` and ``RovingEyeBallistic-v0`` on their defaults."""
    import gymnasium as gym

    from smembed import envs  # noqa: F401  (registers them)

    return gym.make("RovingEye-v0"), gym.make("RovingEyeBallistic-v0")


def evaluation_starts(seed: int, n: int) -> npt.NDArray[np.float64]:
    """Return the seed's evaluation starts (what the training callback draws with that seed)."""
    eye, _ = make_envs()
    return np.asarray(eye.unwrapped.evaluation_starts(n, rng=np.random.default_rng(seed)))


def other_starts(seed: int, n: int, exclude: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """``n`` evaluation-start candidates of the same region that are not in ``exclude``."""
    eye, _ = make_envs()
    rng = np.random.default_rng([seed, 1])
    pool = eye.unwrapped.evaluation_starts(min(3 * n, 5000), rng=rng)
    taken = {tuple(p) for p in exclude}
    fresh = np.array([p for p in pool if tuple(p) not in taken])
    return fresh[rng.permutation(len(fresh))[:n]]


def reached_error(report: Any, n_components: int = 2) -> float | None:
    """Procrustes error of the same distances restricted to the starts that reached the goal.

    A diagnostic beside the paper's error: classical MDS spends its first components on a few
    failed (100-step) trajectories, whose DTW to every other start is huge, so one failure in
    100 can lift the error from 0.04 to 0.6. None when fewer than ``n_components + 2`` starts
    reached the goal, or the report has no distances.
    """
    from smembed.embedding.pipeline import embed_distances

    trajs, d = getattr(report, "trajectories", None), getattr(report, "distances", None)
    if report is None or trajs is None or d is None:
        return None
    ok = np.flatnonzero(trajs.best().reached[:, 0] if trajs.n_samples > 1 else trajs.reached[:, 0])
    if ok.size < n_components + 2:
        return None
    if ok.size == len(d):
        return float(report.procrustes_error)
    sub = embed_distances(
        d[np.ix_(ok, ok)], report.poses[ok], method=report.method, n_components=n_components
    )
    return float(sub.procrustes_error)


# -- the paper's methods ----------------------------------------------------------------------
_METHODS: dict[tuple[int, Budget], dict[str, Any]] = {}


def method_reports(seed: int, b: Budget) -> dict[str, Any]:
    """Every scripted method and the sensor baseline on the seed's evaluation starts.

    Returns
    -------
    dict of str to EmbeddingReport
        Keys :data:`SCRIPTED_METHODS`; each report's ``timings["total"]`` includes fitting.
    """
    key = (seed, b)
    if key in _METHODS:
        return _METHODS[key]
    from smembed.agents import (
        BallisticPolicy,
        EpsilonGradientPolicy,
        GradientPolicy,
        HandCodedOraclePolicy,
    )
    from smembed.embedding import evaluate, evaluate_ballistic, evaluate_sensor_mds
    from smembed.envs import PoseObservation

    eye, ball = make_envs()
    starts = evaluation_starts(seed, b.n_starts)
    out: dict[str, Any] = {}

    def timed(name: str, fn: Any) -> None:
        t0 = time.perf_counter()
        report = fn()
        report.timings["total"] = time.perf_counter() - t0
        out[name] = report

    timed(SENSOR_MDS, lambda: evaluate_sensor_mds(eye, starts))
    timed(GRADIENT, lambda: evaluate(GradientPolicy(eye), eye, starts))
    timed(
        EPSILON,
        lambda: evaluate(
            EpsilonGradientPolicy(eye, seed=seed),
            eye,
            starts,
            n_samples=b.epsilon_samples,
            aggregate="best",
            deterministic=False,
            seed=seed,
        ),
    )
    timed(HAND_CODED, lambda: evaluate(HandCodedOraclePolicy(eye), PoseObservation(eye), starts))
    timed(
        BALLISTIC_FIT,
        lambda: evaluate_ballistic(
            BallisticPolicy(ball, seed=seed, **b.ballistic_kwargs).fit(starts), ball, starts
        ),
    )
    train = other_starts(seed, b.n_starts, starts)
    timed(
        BALLISTIC_OTHER,
        lambda: evaluate_ballistic(
            BallisticPolicy(ball, seed=seed, **b.ballistic_kwargs).fit(train), ball, starts
        ),
    )
    _METHODS[key] = out
    return out


# -- SB3 agents -------------------------------------------------------------------------------
@dataclass
class AgentRun:
    """One trained agent: the model, its checkpoints and its final measurement."""

    label: str
    algo: str
    env_id: str
    seed: int
    model: Any
    history: list[dict[str, Any]]
    """The callback's rows (``timesteps``, ``procrustes_error``, ``mean_score`` ...), each
    with ``error_reached`` (:func:`reached_error`) added."""
    report: Any
    """The final policy's :class:`~embedding.EmbeddingReport` on the seed's starts."""
    wall_time: float
    n_timesteps: int
    hyperparams: dict[str, Any] = field(default_factory=dict)


_AGENTS: dict[tuple[str, int, Budget], AgentRun] = {}


def is_trained(label: str, seed: int, b: Budget) -> bool:
    """Whether :func:`agent_run` has this agent already (trained earlier in this process)."""
    return (label, seed, b) in _AGENTS


def agent_run(label: str, seed: int, b: Budget) -> AgentRun:
    """Train (or reuse from this process) the agent ``label`` of :data:`AGENTS` for ``seed``.

    Training is ``smembed train``'s (:func:`benchmarks.train.prepare`): the hyperparameter
    file's entry and budget, the embedding callback at 10 checkpoints on the seed's evaluation
    starts, no TensorBoard and no figures, in a temporary run folder.
    """
    key = (label, seed, b)
    if key in _AGENTS:
        return _AGENTS[key]
    from stable_baselines3.common.callbacks import BaseCallback

    from smembed.benchmarks.train import TrainConfig, prepare

    algo, env_id = AGENTS[label]
    n_timesteps, overrides = b.agent_overrides(algo, env_id)
    starts = evaluation_starts(seed, b.n_starts)

    _, ball = make_envs()
    one_jump = env_id == "RovingEyeBallistic-v0"

    class ReachedError(BaseCallback):
        """After each checkpoint of the embedding callback, add :func:`reached_error`.

        Not for one-jump agents: "reached" there means a jump within ``goal_radius``.
        """

        def __init__(self, embedding_callback: Any) -> None:
            super().__init__()
            self.cb = embedding_callback

        def _sync(self) -> None:
            for row in self.cb.history:
                if "error_reached" not in row:
                    last = None if one_jump else self.cb.last_report
                    row["error_reached"] = reached_error(last)

        def _on_training_start(self) -> None:
            self._sync()

        def _on_step(self) -> bool:
            self._sync()
            return True

        def _on_training_end(self) -> None:
            self._sync()

    eval_freq = None
    if b.checkpoints is not None:
        n_envs = int(overrides.get("n_envs", 1))
        eval_freq = max(1, int(n_timesteps or 0) // (b.checkpoints * n_envs))
    with tempfile.TemporaryDirectory(prefix="smembed-reproduce-") as folder:
        run = prepare(
            TrainConfig(
                algo=algo,
                env=env_id,
                n_timesteps=n_timesteps,
                seed=seed,
                hyperparams=overrides,
                eval_freq=eval_freq,
                n_eval_starts=b.n_starts,
                tensorboard_log=None,
                log_folder=folder,
                figures=False,
                verbose=0,
            )
        )
        run.embedding_callback.starts = starts  # the same starts as every other method
        run.callbacks.append(ReachedError(run.embedding_callback))
        result = run.train()
    # One jump: measured like the scripted ballistic policies (the jumps are the embedding; the
    # callback's DTW between one-jump sequences is their Euclidean distance, so MDS of it gives
    # the same points up to a rotation, which Procrustes removes).
    from smembed.embedding import evaluate_ballistic

    report = (
        evaluate_ballistic(run.model, ball, starts)
        if one_jump
        else run.embedding_callback.last_report
    )
    out = AgentRun(
        label=label,
        algo=algo,
        env_id=env_id,
        seed=seed,
        model=run.model,
        history=result["history"],
        report=report,
        wall_time=float(result["wall_time"]),
        n_timesteps=run.n_timesteps,
        hyperparams=overrides,
    )
    _AGENTS[key] = out
    return out


# -- statistics and drawing -------------------------------------------------------------------
def spearman(x: Sequence[float | None], y: Sequence[float | None]) -> tuple[float | None, int]:
    """Spearman's rank correlation of the pairs where both are known; None if undefined.

    Returns
    -------
    rho : float or None
        None with fewer than 3 pairs or a constant side.
    n : int
        Pairs used.
    """
    from scipy.stats import spearmanr

    pairs = [(a, b) for a, b in zip(x, y, strict=True) if a is not None and b is not None]
    if len(pairs) < 3:
        return None, len(pairs)
    a, b = np.array(pairs, dtype=float).T
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        return None, len(pairs)
    return float(spearmanr(a, b).statistic), len(pairs)


def draw_embedding(
    ax: Any,
    poses: npt.ArrayLike,
    aligned: npt.ArrayLike | None,
    goal: npt.ArrayLike,
    *,
    title: str,
    colors: npt.ArrayLike,
) -> None:
    """One panel in image coordinates (``y`` down): true poses, aligned points, a segment each.

    ``aligned=None`` draws the ground truth alone. Points keep their colour across panels, so
    a start can be followed from the truth to each embedding.
    """
    from matplotlib.collections import LineCollection

    p = np.asarray(poses, dtype=float)[:, :2]
    c = np.asarray(colors)
    if aligned is None:
        ax.scatter(p[:, 0], p[:, 1], s=16, c=c, edgecolors="k", linewidths=0.3, zorder=3)
    else:
        q = np.asarray(aligned, dtype=float)[:, :2]
        ax.add_collection(
            LineCollection(list(np.stack([p, q], axis=1)), colors="0.6", linewidths=0.7)
        )
        ax.scatter(p[:, 0], p[:, 1], s=6, c="0.35", zorder=3, label="true pose")
        ax.scatter(
            q[:, 0],
            q[:, 1],
            s=16,
            c=c,
            edgecolors="k",
            linewidths=0.3,
            zorder=4,
            label="embedding (aligned)",
        )
    g = np.asarray(goal, dtype=float)
    ax.scatter([g[0]], [g[1]], s=90, marker="*", c="tab:green", edgecolors="k", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    if not ax.yaxis_inverted():
        ax.invert_yaxis()
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px)")
    ax.set_title(title, fontsize="small")
    ax.tick_params(labelsize="x-small")


def pose_colors(poses: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """RGBA colours from the poses' positions (hue: angle about their centre)."""
    from matplotlib import colormaps

    p = np.asarray(poses, dtype=float)[:, :2]
    d = p - p.mean(axis=0)
    angle = (np.arctan2(d[:, 1], d[:, 0]) / (2 * np.pi)) % 1.0
    out: npt.NDArray[np.float64] = colormaps["hsv"](angle)
    return out
