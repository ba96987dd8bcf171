"""What the RovingEye experiments (``table1``, ``scree``, ``figure6``, ``beyond-eye``) share.

:class:`EyeWork` holds one world's shared work (an image and how its evaluation starts are
drawn): per seed the evaluation starts (uniform in the largest region of attraction, the same
for every method), the paper's methods measured on them, and SB3 agents trained with ``smembed
train``'s own code and hyperparameter files, each computed once per object. An experiment run
alone makes its own; ``smembed reproduce all`` makes one and passes it to every experiment that
names it (``SHARED_WORK``), so ``table1`` and ``beyond-eye`` train each agent once.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.benchmarks.common.tables import spearman
from smembed.benchmarks.reproduce.config import ReproduceConfig

__all__ = [
    "AGENTS",
    "BALLISTIC_FIT",
    "BALLISTIC_OTHER",
    "BY_CONSTRUCTION",
    "EPSILON",
    "GRADIENT",
    "HAND_CODED",
    "PAPER_METHODS",
    "SCRIPTED_METHODS",
    "SENSOR_MDS",
    "AgentRun",
    "Budget",
    "EyeWork",
    "budget",
    "draw_embedding",
    "reached_error",
    "spearman",
    "synthetic_image",
]

SENSOR_MDS = "MDS (sensor)"
GRADIENT = "gradient"
EPSILON = "epsilon-gradient"
HAND_CODED = "hand-coded (oracle)"
BALLISTIC_FIT = "ballistic (fit on these starts)"
BALLISTIC_OTHER = "ballistic (fit on other starts)"
#: Rows whose error is true by construction: the jump learned on a start *is* goal - start, and
#: the Procrustes error of (goal - s) against s is 0. Shown, labelled, and left out of every
#: ordering, rank correlation and verdict.
BY_CONSTRUCTION = (BALLISTIC_FIT,)
#: Table I's methods, in the paper's order. The ballistic one that counts is fit on other
#: starts and must generalise to the evaluation starts.
PAPER_METHODS = (SENSOR_MDS, GRADIENT, EPSILON, HAND_CODED, BALLISTIC_OTHER)
SCRIPTED_METHODS = (SENSOR_MDS, GRADIENT, EPSILON, HAND_CODED, BALLISTIC_FIT, BALLISTIC_OTHER)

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


class EyeWork:
    """One RovingEye world's shared work: starts, measured methods and trained agents per seed.

    Parameters
    ----------
    config : ReproduceConfig
        Its ``image`` (None: the env's default photograph), ``eval_starts`` and budget.

    Each method's reports and each agent are computed on first use and kept in this object (not
    in the process), so two experiments given the same object share them and an experiment
    given a fresh one computes everything it needs.
    """

    def __init__(self, config: ReproduceConfig) -> None:
        self.budget = budget(config)
        self.image = config.image
        self.eval_starts = config.eval_starts
        self._methods: dict[int, dict[str, Any]] = {}
        self._agents: dict[tuple[str, int], AgentRun] = {}

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """``gym.make`` keywords of this world (the same for training and evaluation)."""
        kwargs: dict[str, Any] = {"eval_starts": self.eval_starts}
        if self.image is not None:
            kwargs["image"] = self.image
        return kwargs

    @property
    def world(self) -> str:
        """The image, as the summaries name it."""
        return "the default photograph (china.jpg)" if self.image is None else f"`{self.image}`"

    def make_envs(self) -> tuple[Any, Any]:
        """``RovingEye-v0`` and ``RovingEyeBallistic-v0`` in this world."""
        import gymnasium as gym

        from smembed import envs  # noqa: F401  (registers them)

        kw = self.env_kwargs
        return gym.make("RovingEye-v0", **kw), gym.make("RovingEyeBallistic-v0", **kw)

    def evaluation_starts(self, seed: int) -> npt.NDArray[np.float64]:
        """Return the seed's evaluation starts (what the training callback draws with it)."""
        from smembed.embedding.protocol import draw_starts

        eye, _ = self.make_envs()
        return draw_starts(eye, self.budget.n_starts, seed)

    def other_starts(self, seed: int, exclude: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """As many start candidates of the same region as the budget's, none in ``exclude``."""
        eye, _ = self.make_envs()
        n = self.budget.n_starts
        rng = np.random.default_rng([seed, 1])
        base = eye.unwrapped
        pool = base.evaluation_starts(min(3 * n, 5000, len(base.start_candidates)), rng=rng)
        taken = {tuple(p) for p in exclude}
        fresh = np.array([p for p in pool if tuple(p) not in taken])
        return fresh[rng.permutation(len(fresh))[:n]]

    # -- the paper's methods ------------------------------------------------------------------
    def method_reports(self, seed: int) -> dict[str, Any]:
        """Every scripted method and the sensor baseline on the seed's evaluation starts.

        Returns
        -------
        dict of str to EmbeddingReport
            Keys :data:`SCRIPTED_METHODS`; each report's ``timings["total"]`` includes fitting.
        """
        if seed not in self._methods:
            self._methods[seed] = {name: _timed(fn) for name, fn in self._method_jobs(seed).items()}
        return self._methods[seed]

    def _method_jobs(self, seed: int) -> dict[str, Callable[[], Any]]:
        from smembed.agents import (
            BallisticPolicy,
            EpsilonGradientPolicy,
            GradientPolicy,
            HandCodedOraclePolicy,
        )
        from smembed.embedding import evaluate, evaluate_ballistic, evaluate_sensor_mds
        from smembed.envs import PoseObservation

        b = self.budget
        eye, ball = self.make_envs()
        starts = self.evaluation_starts(seed)

        def ballistic(train: npt.NDArray[np.float64]) -> Any:
            policy = BallisticPolicy(ball, seed=seed, **b.ballistic_kwargs).fit(train)
            return evaluate_ballistic(policy, ball, starts)

        epsilon: dict[str, Any] = {
            "n_samples": b.epsilon_samples,
            "aggregate": "best",
            "deterministic": False,
        }
        return {
            SENSOR_MDS: lambda: evaluate_sensor_mds(eye, starts),
            GRADIENT: lambda: evaluate(GradientPolicy(eye), eye, starts),
            EPSILON: lambda: evaluate(
                EpsilonGradientPolicy(eye, seed=seed), eye, starts, seed=seed, **epsilon
            ),
            HAND_CODED: lambda: evaluate(HandCodedOraclePolicy(eye), PoseObservation(eye), starts),
            BALLISTIC_FIT: lambda: ballistic(starts),
            BALLISTIC_OTHER: lambda: ballistic(self.other_starts(seed, starts)),
        }

    # -- SB3 agents ---------------------------------------------------------------------------
    def is_trained(self, label: str, seed: int) -> bool:
        """Whether :meth:`agent_run` has this agent already."""
        return (label, seed) in self._agents

    def agent_run(self, label: str, seed: int) -> AgentRun:
        """Train (or reuse) the agent ``label`` of :data:`AGENTS` for ``seed``.

        Training is ``smembed train``'s (:func:`benchmarks.train.prepare`): the hyperparameter
        file's entry and budget, the embedding callback at its default checkpoints
        (:func:`~smembed.embedding.callback.checkpoint_every`; ``--quick``: 2) on the seed's
        evaluation starts, trained quietly (:meth:`~smembed.benchmarks.train.TrainConfig.quiet`)
        in a temporary run folder.
        """
        if (label, seed) not in self._agents:
            self._agents[label, seed] = self._train(label, seed)
        return self._agents[label, seed]

    def _train(self, label: str, seed: int) -> AgentRun:
        algo, env_id = AGENTS[label]
        one_jump = env_id == "RovingEyeBallistic-v0"
        n_timesteps, overrides = self.budget.agent_overrides(algo, env_id)
        starts = self.evaluation_starts(seed)
        with tempfile.TemporaryDirectory(prefix="smembed-reproduce-") as folder:
            run = self._prepare(algo, env_id, seed, n_timesteps, overrides, folder)
            # The callback drew its starts with the seed, as every other method's were drawn.
            assert np.array_equal(run.embedding_callback.starts, starts)
            run.callbacks.append(_reached_error_callback(run.embedding_callback, one_jump))
            result = run.train()
        return AgentRun(
            label=label,
            algo=algo,
            env_id=env_id,
            seed=seed,
            model=run.model,
            history=result["history"],
            report=self._final_report(run, one_jump, starts),
            wall_time=float(result["wall_time"]),
            n_timesteps=run.n_timesteps,
            hyperparams=overrides,
        )

    def _prepare(
        self,
        algo: str,
        env_id: str,
        seed: int,
        n_timesteps: int | None,
        overrides: dict[str, Any],
        folder: str,
    ) -> Any:
        from smembed.benchmarks.train import TrainConfig, prepare
        from smembed.embedding.callback import checkpoint_every

        eval_freq = None
        if self.budget.checkpoints is not None:
            n_envs = int(overrides.get("n_envs", 1))
            eval_freq = checkpoint_every(n_timesteps or 0, n_envs, self.budget.checkpoints)
        return prepare(
            TrainConfig.quiet(
                folder,
                algo=algo,
                env=env_id,
                n_timesteps=n_timesteps,
                seed=seed,
                env_kwargs=self.env_kwargs,
                hyperparams=overrides,
                eval_freq=eval_freq,
                n_eval_starts=self.budget.n_starts,
            )
        )

    def _final_report(self, run: Any, one_jump: bool, starts: npt.NDArray[np.float64]) -> Any:
        """Measure the final policy; one jump: like the scripted ballistic policies.

        The jumps are the embedding; the callback's DTW between one-jump sequences is their
        Euclidean distance, so MDS of it gives the same points up to a rotation, which
        Procrustes removes.
        """
        if not one_jump:
            return run.embedding_callback.last_report
        from smembed.embedding import evaluate_ballistic

        _, ball = self.make_envs()
        return evaluate_ballistic(run.model, ball, starts)


def _timed(fn: Callable[[], Any]) -> Any:
    t0 = time.perf_counter()
    report = fn()
    report.timings["total"] = time.perf_counter() - t0
    return report


def _reached_error_callback(embedding_callback: Any, one_jump: bool) -> Any:
    """Return a callback that adds :func:`reached_error` to the embedding callback's rows.

    Defined here so that SB3 (and torch) are imported only when an agent trains.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class ReachedError(BaseCallback):
        """After each checkpoint of the embedding callback, add :func:`reached_error`.

        Not for one-jump agents: "reached" there means a jump within ``goal_radius``.
        """

        def __init__(self, embedding_callback: Any, one_jump: bool) -> None:
            super().__init__()
            self.cb = embedding_callback
            self.one_jump = one_jump

        def _sync(self) -> None:
            for row in self.cb.history:
                if "error_reached" not in row:
                    last = None if self.one_jump else self.cb.last_report
                    row["error_reached"] = reached_error(last)

        def _on_training_start(self) -> None:
            self._sync()

        def _on_step(self) -> bool:
            self._sync()
            return True

        def _on_training_end(self) -> None:
            self._sync()

    return ReachedError(embedding_callback, one_jump)


def synthetic_image(seed: int = 0, shape: tuple[int, int] = (214, 320)) -> npt.NDArray[np.uint8]:
    """Make a smooth synthetic image: a sum of 14 random Gaussian blobs, scaled to 0..255.

    ``benchmarks/images/blobs.png`` is ``synthetic_image()`` (a test checks it): a held-out world
    with no texture, where every intensity change is a slow slope.
    """
    rng = np.random.default_rng(seed)
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    out = np.zeros(shape)
    for _ in range(14):
        cx, cy = rng.uniform(0, w), rng.uniform(0, h)
        sigma, amp = rng.uniform(12, 40), rng.uniform(0.3, 1.0)
        out += amp * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * sigma**2))
    out = (out - out.min()) / (out.max() - out.min())
    return np.rint(255 * out).astype(np.uint8)


# -- statistics and drawing -------------------------------------------------------------------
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
