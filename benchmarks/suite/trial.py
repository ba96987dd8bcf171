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

import tempfile
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.benchmarks.suite.definition import BAND, ORACLE, RANDOM, Experiment
from smembed.benchmarks.train.untrained import Untrained

Emit = Callable[[dict[str, Any]], None]

#: The column that numbers the optimal-policy band's draws (empty in every other row).
DRAW = "draw"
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

    @property
    def trial_id(self) -> str:
        """``experiment|algo|seed``: the key of the trial in the results tables."""
        return trial_id(self.experiment.id, self.algo, self.seed)


def trial_id(experiment: str, algo: str, seed: int) -> str:
    """Return the key of a trial in ``results.csv`` and ``trials.csv``."""
    return f"{experiment}|{algo}|{seed}"


def row_key(row: dict[str, Any]) -> tuple[str, str, str]:
    """Return the unique key of a ``results.csv`` row: (trial, checkpoint, draw).

    ``draw`` is empty except in the band's rows (module docstring).
    """
    draw = row.get(DRAW)
    return (str(row["trial"]), str(row["checkpoint"]), "" if draw is None else str(draw))


class TrialSkipped(Exception):
    """The algorithm cannot run on this experiment (the message says why); not retried."""


def evaluation_starts(env: Any, n: int | None, seed: int) -> npt.NDArray[np.float64]:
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
    if spec.algo in (RANDOM, ORACLE):
        return _reference(spec, tagged)
    return _learner(spec, tagged)


def _callback(eval_env: Any, spec: TrialSpec, starts: Any, eval_freq: int = 1) -> Any:
    from smembed.embedding.callback import SensorimotorEmbeddingCallback

    return SensorimotorEmbeddingCallback(
        eval_env, eval_freq, starts=starts, seed=spec.seed, log_figures=False, verbose=0
    )


def _reference(spec: TrialSpec, emit: Emit) -> float:
    """Measure the random walk or the oracle once, through the callback."""
    import gymnasium as gym
    from stable_baselines3.common.logger import Logger

    from smembed import envs
    from smembed.agents.scripted import (
        HandCodedOraclePolicy,
        ShortestPathOraclePolicy,
        WaypointOraclePolicy,
    )
    from smembed.embedding import recipes  # noqa: F401  (registers the recipes' ids)
    from smembed.embedding.rollouts import RandomPolicy

    exp = spec.experiment
    env = gym.make(exp.env, **exp.env_kwargs)
    starts = evaluation_starts(env, exp.starts, spec.seed)
    policy: Any
    if spec.algo == RANDOM:
        policy = RandomPolicy(env.action_space, seed=spec.seed)
    elif isinstance(env.unwrapped, envs.GridWorldEnv):
        policy, env = ShortestPathOraclePolicy(env), envs.PoseObservation(env)
    elif isinstance(env.unwrapped, envs.RovingEyeEnv):
        policy, env = HandCodedOraclePolicy(env), envs.PoseObservation(env)
    else:
        try:  # a gymnasium-robotics maze (SensorimotorPointMaze-*): the waypoint oracle
            policy = WaypointOraclePolicy(env)
        except TypeError:
            raise TrialSkipped(f"no oracle is known for {type(env.unwrapped).__name__}") from None
    cb = _callback(env, spec, starts)
    cb.init_callback(Untrained(policy, Logger(None, [])))
    cb.checkpoint()
    emit(cb.history[-1])
    env.close()
    return float(cb.total_time)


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
    """Train with ``smembed train``'s code; forward every checkpoint row."""
    from stable_baselines3.common.callbacks import BaseCallback

    from smembed.benchmarks.train import TrainConfig, prepare, resolve
    from smembed.embedding.callback import checkpoint_every

    exp = spec.experiment
    with tempfile.TemporaryDirectory(prefix="smembed-trial-") as tmp:
        config = TrainConfig(
            algo=spec.algo,
            env=exp.env,
            n_timesteps=spec.budget,
            seed=spec.seed,
            env_kwargs=dict(exp.env_kwargs),
            hyperparams=dict(exp.hyperparams.get(spec.algo.lower(), {})),
            n_eval_starts=exp.starts,
            tensorboard_log=None,
            log_folder=tmp,
            figures=False,
            num_threads=1,
            verbose=0,
        )
        settings = resolve(config)
        if not settings.batch:  # batch algorithms (LSPI): every iteration is a checkpoint
            every = checkpoint_every(spec.budget, settings.n_envs, spec.checkpoints)
            config = replace(config, eval_freq=every)
        try:
            run = prepare(config)
        except ValueError as e:
            # The algorithm cannot act in this env (train.make_model's wording of SB3's and
            # LSPI's checks): a skip with the reason, not a failed trial.
            if "action space" in str(e):
                raise TrialSkipped(str(e).split(":")[0]) from e
            raise
        cb = run.embedding_callback

        class Forward(BaseCallback):
            """Hand each new row of the embedding callback to ``emit`` (it runs after it)."""

            sent = 0

            def _forward(self) -> None:
                while self.sent < len(cb.history):
                    emit(cb.history[self.sent])
                    self.sent += 1

            def _on_step(self) -> bool:
                self._forward()
                return True

            def _on_training_end(self) -> None:
                self._forward()

        forward = Forward()
        run.callbacks.append(forward)
        run.train()
        forward._forward()
    return float(cb.total_time)
