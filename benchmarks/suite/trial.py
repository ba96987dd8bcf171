"""One trial of the suite: (experiment, algorithm, seed), measured at every checkpoint.

A learner is built and trained by ``smembed train``'s own code (:func:`benchmarks.train.prepare`:
hyperparameter files, env checks, the :class:`embedding.SensorimotorEmbeddingCallback`), with
the suite's budget and checkpoint schedule, no TensorBoard and no figures. The references go
through the same callback, so their rows have the same columns: the random walk
(:class:`embedding.RandomPolicy`, the floor) and the oracle (the ceiling; it reads the true
pose through :class:`envs.PoseObservation`: :class:`agents.ShortestPathOraclePolicy` on
GridWorld, :class:`agents.HandCodedOraclePolicy` on RovingEye), and in suites with a ``band``
the optimal-policy band (``optimal``): ``spec.policies`` optimal policies with random
tie-breaks (GridWorld: a random shortest move per cell; RovingEye: the oracle aiming at a point
drawn within half the goal radius of the goal; PointMaze: the waypoint oracle with a random
shortest next cell and a random aim point per cell), each measured on the same starts.

The band is one trial per (experiment, seed) whose rows are its draws: every row has
``checkpoint`` 0 and ``timesteps`` 0 (nothing is trained) and a ``draw`` column (0, 1, ...)
that no other trial's rows have, so the key of a row is (``trial``, ``checkpoint``, ``draw``)
(:func:`row_key`) and no curve or score takes a draw for a checkpoint.

Every row the callback makes is handed to ``emit`` at once, whatever its columns: a measure
added to the callback's row is a new column of the suite's results table with nothing changed
here.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.benchmarks.suite.definition import (
    BAND,
    ECHO,
    NORMALIZED,
    ORACLE,
    RANDOM,
    Experiment,
    Reading,
)
from smembed.benchmarks.train.untrained import Untrained
from smembed.embedding.bridges import is_bridge_row

Emit = Callable[[dict[str, Any]], None]

#: The column that numbers the optimal-policy band's draws and the oracle's fresh-start draws
#: (empty in every other row).
DRAW = "draw"
#: Seeds the oracle's fresh draws of starts apart from the trial's own (``[seed, FRESH_STARTS,
#: k]``).
FRESH_STARTS = 7001
#: How far the RovingEye band's aim point may be from the goal, as a share of the goal radius.
BAND_JITTER = 0.5
#: How far a maze band draw's aim points may be from the cells' centres, as a share of the most
#: that keeps the ball off the walls: every draw reached the goal from every start even at 1
#: (20 draws, UMaze 70 and Medium 260 starts), so half leaves a margin of two; the episodes
#: stay as long as the reference's (UMaze: 67 steps on average, 68 without jitter).
MAZE_BAND_JITTER = 0.5


@dataclass(frozen=True)
class TrialSpec:
    """What one trial runs (picklable: it travels to a Ray worker)."""

    experiment: Experiment
    algo: str
    seed: int
    budget: int
    checkpoints: int
    policies: int = 0
    """Draws of the optimal-policy band (the ``optimal`` reference only)."""
    reading: Reading | None = None
    """How a levels-format suite reads its runs (None: at ``checkpoints`` evenly spaced)."""
    learner: str | None = None
    """The class a plug-in is built from (``package.module:ClassName``) when ``algo`` is its
    name in the tables (a suite file's ``learners``); None: ``algo`` names the class."""

    @property
    def trial_id(self) -> str:
        """``experiment|algo|seed``: the key of the trial in the results tables."""
        return trial_id(self.experiment.id, self.algo, self.seed)


def trial_id(experiment: str, algo: str, seed: int) -> str:
    """Return the key of a trial in ``results.csv`` and ``trials.csv``."""
    return f"{experiment}|{algo}|{seed}"


def row_key(row: dict[str, Any]) -> tuple[str, str, str]:
    """Return the unique key of a ``results.csv`` row: (trial, checkpoint, draw).

    ``draw`` is empty except in the band's rows (module docstring); a bridge's row
    (:mod:`embedding.bridges`) shares its ``checkpoint`` with its bracket's lower end and is
    told apart by ``@<bridge_hi>:<bridge_alpha>`` after it.
    """
    draw = row.get(DRAW)
    point = str(row["checkpoint"])
    if is_bridge_row(row):
        point += f"@{row.get('bridge_hi')}:{row['bridge_alpha']}"
    return (str(row["trial"]), point, "" if draw is None else str(draw))


class TrialSkipped(Exception):
    """The algorithm cannot run on this experiment (the message says why); not retried."""


def evaluation_starts(
    env: Any, n: int | None, seed: int | np.random.Generator
) -> npt.NDArray[np.float64]:
    """Return the starts of a trial: the same for every algorithm of an (experiment, seed).

    Drawn exactly as the callback draws them (``evaluation_starts(n, rng=default_rng(seed))``),
    so that learners and references are measured on the same starts.
    """
    from smembed.embedding.protocol import draw_starts

    return draw_starts(env, n, seed)


def run_trial(spec: TrialSpec, emit: Emit) -> dict[str, Any]:
    """Run one trial; hand each checkpoint's row to ``emit``; return the trial's summary.

    Returns
    -------
    dict
        ``status`` (``done`` or ``skipped``), ``reason`` (skipped), ``wall_time`` (s),
        ``eval_time`` (s spent measuring), ``n_rows``, ``attempt`` (a fresh id per call, so that
        rows of a retried attempt can be told apart).
    """
    import numba
    import torch

    # Trials share the machine's cores: one thread each (torch, and numba's parallel DTW).
    torch.set_num_threads(1)
    numba.set_num_threads(1)
    attempt = uuid.uuid4().hex[:8]
    t0 = time.perf_counter()
    n_rows = 0

    def tagged(row: dict[str, Any]) -> None:
        nonlocal n_rows
        n_rows += 1
        emit(
            {
                "trial": spec.trial_id,
                "attempt": attempt,
                "experiment": spec.experiment.id,
                "algo": spec.algo,
                "seed": spec.seed,
                "budget": spec.budget,
                **row,
            }
        )

    try:
        eval_time = _dispatch(spec, tagged)
    except TrialSkipped as e:
        return {
            "status": "skipped",
            "reason": str(e),
            "attempt": attempt,
            "n_rows": 0,
            "wall_time": time.perf_counter() - t0,
            "eval_time": 0.0,
        }
    return {
        "status": "done",
        "reason": "",
        "attempt": attempt,
        "n_rows": n_rows,
        "wall_time": time.perf_counter() - t0,
        "eval_time": eval_time,
    }


def _dispatch(spec: TrialSpec, tagged: Emit) -> float:
    """Run the trial's kind (band, reference or learner); return the seconds spent measuring.

    Raises :class:`TrialSkipped` when the experiment skips the algorithm.
    """
    reason = spec.experiment.skip.get(spec.algo.lower())
    if reason:
        raise TrialSkipped(reason)
    if spec.algo == BAND:
        return _band(spec, tagged)
    if spec.algo in (RANDOM, ORACLE, ECHO):
        return _reference(spec, tagged)
    return _learner(spec, tagged)


def _callback(eval_env: Any, spec: TrialSpec, starts: Any, eval_freq: int = 1) -> Any:
    from smembed.embedding.callback import SensorimotorEmbeddingCallback

    return SensorimotorEmbeddingCallback(
        eval_env, eval_freq, starts=starts, seed=spec.seed, log_figures=False, verbose=0
    )


def _reference_policy(env: Any, algo: str, seed: int) -> tuple[Any, Any]:
    """Return the random walk, the pose echo or the oracle on this env's kind, and its env."""
    from smembed import envs
    from smembed.agents.scripted import (
        HandCodedOraclePolicy,
        ShortestPathOraclePolicy,
        WaypointOraclePolicy,
    )
    from smembed.embedding.rollouts import RandomPolicy

    if algo == RANDOM:
        return RandomPolicy(env.action_space, seed=seed), env
    if algo == ECHO:  # a null model: it sees what the learners see (issue 33)
        from smembed.embedding.nulls import PoseEchoPolicy

        return PoseEchoPolicy(env.observation_space, env.action_space, seed=seed), env
    if isinstance(env.unwrapped, envs.GridWorldEnv):
        return ShortestPathOraclePolicy(env), envs.PoseObservation(env)
    if isinstance(env.unwrapped, envs.RovingEyeEnv):
        return HandCodedOraclePolicy(env), envs.PoseObservation(env)
    try:  # a gymnasium-robotics maze (SensorimotorPointMaze-*): the waypoint oracle
        return WaypointOraclePolicy(env), env
    except TypeError:
        raise TrialSkipped(f"no oracle is known for {type(env.unwrapped).__name__}") from None


def _reference(spec: TrialSpec, emit: Emit) -> float:
    """Measure the random walk or the oracle once, through the callback.

    In a levels-format suite the oracle is also measured on ``reading.fresh_starts`` fresh
    draws of starts (rows with ``draw`` 1, 2, ...: the measurement's own spread, for the
    margin), where the experiment samples its starts (``starts`` a number).
    """
    import gymnasium as gym
    from stable_baselines3.common.logger import Logger

    import smembed.envs  # noqa: F401  (registers the envs)
    from smembed.embedding import recipes  # noqa: F401  (registers the recipes' ids)

    exp = spec.experiment
    env = gym.make(exp.env, **exp.env_kwargs)
    policy, measured = _reference_policy(env, spec.algo, spec.seed)
    fresh = spec.reading.fresh_starts if spec.reading and exp.starts is not None else 0
    draws = [0, *range(1, fresh + 1)] if spec.algo == ORACLE else [0]
    total = 0.0
    for k in draws:
        draw = spec.seed if k == 0 else np.random.default_rng([spec.seed, FRESH_STARTS, k])
        starts = evaluation_starts(env, exp.starts, draw)
        cb = _callback(measured, spec, starts)
        cb.init_callback(Untrained(policy, Logger(None, [])))
        cb.checkpoint()
        emit({**cb.history[-1], DRAW: k} if k else cb.history[-1])
        total += float(cb.total_time)
    env.close()
    return total


def reference_scores(spec: TrialSpec, env: Any, starts: Any) -> dict[str, float]:
    """Return the random walk's and the oracle's mean score on ``starts`` (the references').

    Rolled out as the reference trials' callback rolls them out (same policies, seeds and step
    cap), so the numbers are theirs; a learner's trial normalises its quality with them.
    """
    from smembed.embedding.pipeline import policy_quality
    from smembed.embedding.rollouts import rollout

    out = {}
    for algo in (RANDOM, ORACLE):
        policy, measured = _reference_policy(env, algo, spec.seed)
        trajs = rollout(policy, measured, starts, seed=spec.seed)
        out[algo] = policy_quality(trajs, measured)[2]
    return out


def _band_policy(env: Any, seed: int, draw: int) -> tuple[Any, Any]:
    """Draw ``draw`` of the optimal-policy band on this env's kind, and the env it acts in."""
    from smembed import envs
    from smembed.agents import scripted

    rng = np.random.default_rng([seed, draw])  # the same draws for every run of this seed
    if isinstance(env.unwrapped, envs.GridWorldEnv):
        return scripted.ShortestPathOraclePolicy(env, seed=rng), envs.PoseObservation(env)
    if isinstance(env.unwrapped, envs.RovingEyeEnv):
        policy = scripted.HandCodedOraclePolicy(env, jitter=BAND_JITTER, seed=rng)
        return policy, envs.PoseObservation(env)
    try:  # a gymnasium-robotics maze (SensorimotorPointMaze-*)
        return scripted.WaypointOraclePolicy(env, jitter=MAZE_BAND_JITTER, seed=rng), env
    except TypeError:
        raise TrialSkipped(
            f"no optimal-policy band is known for {type(env.unwrapped).__name__}"
        ) from None


def _band(spec: TrialSpec, emit: Emit) -> float:
    """Measure ``spec.policies`` optimal policies with random tie-breaks on the same starts."""
    import gymnasium as gym
    from stable_baselines3.common.logger import Logger

    import smembed.envs  # noqa: F401  (registers the envs)

    exp = spec.experiment
    env = gym.make(exp.env, **exp.env_kwargs)
    starts = evaluation_starts(env, exp.starts, spec.seed)
    total = 0.0
    for k in range(spec.policies):
        policy, measured_env = _band_policy(env, spec.seed, k)
        cb = _callback(measured_env, spec, starts)
        cb.init_callback(Untrained(policy, Logger(None, [])))
        cb.checkpoint()
        emit({**cb.history[-1], DRAW: k})
        total += float(cb.total_time)
    env.close()
    return total


def _learner(spec: TrialSpec, emit: Emit) -> float:
    """Train with ``smembed train``'s settings and builders; every row goes to ``emit``.

    The settings are resolved once (hyperparameter file, the experiment's overrides); the
    envs and the model are ``smembed train``'s; no run folder is made. The embedding
    callback's only writer is a :class:`embedding.writers.RowWriter` handing each row to
    ``emit`` as it is measured. A levels-format suite's learner is read by
    :class:`embedding.reading.LevelReadingCallback` at the experiment's levels; before, at
    ``checkpoints`` evenly spaced checkpoints.
    """
    from stable_baselines3.common.callbacks import CallbackList

    from smembed.benchmarks.train import TrainConfig, make_envs, make_model, resolve
    from smembed.embedding.writers import RowWriter

    exp = spec.experiment
    config = TrainConfig.quiet(
        algo=spec.learner or spec.algo,
        env=exp.env,
        n_timesteps=spec.budget,
        seed=spec.seed,
        env_kwargs=dict(exp.env_kwargs),
        hyperparams=dict(exp.hyperparams.get(spec.algo.lower(), {})),
        n_eval_starts=exp.starts,
        num_threads=1,
    )
    s = resolve(config)
    train_env, eval_env = make_envs(s)
    try:
        model = make_model(s, train_env)
    except ValueError as e:
        # The algorithm cannot act in this env (train.make_model's wording of SB3's and LSPI's
        # checks): a skip with the reason, not a failed trial.
        train_env.close()
        eval_env.close()
        if "action space" in str(e):
            raise TrialSkipped(str(e).split(":")[0]) from e
        raise
    cb = _learner_callback(spec, s, eval_env, RowWriter(emit))
    cb.setup(model)
    try:
        model.learn(
            s.n_timesteps, callback=CallbackList([cb, *(c(**kw) for c, kw in s.zoo.callbacks)])
        )
    finally:
        train_env.close()
        eval_env.close()
    return float(cb.total_time + getattr(cb, "quality_time", 0.0))


def _learner_callback(spec: TrialSpec, s: Any, eval_env: Any, writer: Any) -> Any:
    """Return the learner's embedding callback: at quality levels (v3) or at checkpoints."""
    from smembed.embedding.callback import SensorimotorEmbeddingCallback, checkpoint_every
    from smembed.embedding.reading import LevelReadingCallback

    exp, cfg = spec.experiment, s.config
    common = {
        "n_eval_starts": exp.starts,
        "distance": cfg.distance,
        "max_steps": cfg.eval_max_steps,
        "seed": spec.seed,
        "log_figures": False,
        "writers": [writer],
    }
    if spec.reading is None:
        every = 1 if s.batch else checkpoint_every(spec.budget, s.n_envs, spec.checkpoints)
        return SensorimotorEmbeddingCallback(eval_env, every, **common)
    cb = LevelReadingCallback(
        eval_env,
        levels=exp.levels,
        quality=exp.quality,
        n_snapshots=spec.reading.snapshots,
        coarse=spec.reading.coarse,
        bridge_steps=spec.reading.bridge_steps,
        bridge_tolerance=spec.reading.bridge_tolerance,
        **common,
    )
    if exp.quality == NORMALIZED:  # against the references on the same starts
        import gymnasium as gym

        ref_env = gym.make(exp.env, **exp.env_kwargs)
        refs = reference_scores(spec, ref_env, cb.starts)
        ref_env.close()
        cb.quality = _normalized(refs[RANDOM], refs[ORACLE])
        writer.emit = _with_refs(writer.emit, refs)
    return cb


def _normalized(lo: float, hi: float) -> Any:
    """Return the normalised score of a row, ``(mean_score - lo) / (hi - lo)`` (NaN: no span)."""

    def quality(row: dict[str, Any]) -> float:
        span = hi - lo
        score = row.get("mean_score")
        if score is None or not abs(span) > 1e-12:
            return float("nan")
        return (float(score) - lo) / span

    return quality


def _with_refs(emit: Emit, refs: dict[str, float]) -> Emit:
    """``emit`` with the reference scores the trial normalised by written into every row."""

    def tagged(row: dict[str, Any]) -> None:
        emit({**row, "ref_random_score": refs[RANDOM], "ref_oracle_score": refs[ORACLE]})

    return tagged
