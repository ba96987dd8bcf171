"""Batched rollouts of a policy from many start poses: one ``predict`` call per time step.

Each start (and each sample of it) gets its own ``copy.deepcopy`` of the environment, reset with
``reset(seed=<drawn from the rollout's Generator>, options={"start": pose})``. At every time step
the observations of all unfinished copies are stacked into one batch and the policy is asked
once; a copy stops when its episode terminates (the goal, ``info["is_success"]``), is truncated
(the env's own time limit) or reaches the step cap. A trajectory that never reaches the goal is
kept and flagged in ``Trajectories.reached``. An env wrapped in nothing but gymnasium's bookkeeping
wrappers (:data:`BOOKKEEPING_WRAPPERS`, what ``gym.make`` adds) has ``env.unwrapped`` copied and
stepped instead, capped where its ``TimeLimit`` would truncate: the same trajectories, without a
copy of the wrappers or their calls at every step.

An environment that offers the batch protocol (``reset_batch``/``step_batch``,
:mod:`embedding.protocol`; GridWorld and RovingEye do) is not copied at all: every trajectory is
a pose and a step count, and one ``step_batch`` call per time step moves all unfinished ones, with
the same trajectories as the copies would give. The step loop records, per step, which
trajectories moved, their actions and their new poses; the trajectories are assembled from those
records at the end (one ``motor_vectors`` call for all actions).

The rollouts come back as :class:`~embedding.trajectories.Trajectories` (whose module says which
sequences the distances receive); :class:`~embedding.random_policy.RandomPolicy`, the random
walk, is a module of its own. Both names are re-exported here.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed._checks import Int, check
from smembed.embedding._threads import torch_threads
from smembed.embedding.protocol import Policy, check_sensorimotor_env, draw_starts, motor_of
from smembed.embedding.random_policy import RandomPolicy
from smembed.embedding.trajectories import Trajectories

__all__ = ["RandomPolicy", "Trajectories", "resolve_max_steps", "rollout"]

#: Step cap when neither ``max_steps``, ``env.spec.max_episode_steps`` nor
#: ``env.unwrapped.max_steps`` gives one.
DEFAULT_MAX_STEPS = 100


def resolve_max_steps(env: Any, max_steps: int | None) -> int:
    """``max_steps`` if given, else ``env.spec.max_episode_steps``, else the env's own limit.

    The env's own limit is ``env.unwrapped.max_steps`` (an int >= 1), for environments that
    count their steps themselves (RovingEye, Minigrid); without any of these, 100.
    """
    if max_steps is None:
        spec = getattr(env, "spec", None)
        limit = getattr(spec, "max_episode_steps", None)
        if limit:
            return int(limit)
        own = getattr(getattr(env, "unwrapped", env), "max_steps", None)
        if isinstance(own, (int, np.integer)) and not isinstance(own, bool) and own >= 1:
            return int(own)
        return DEFAULT_MAX_STEPS
    return int(check("max_steps", max_steps, Int(low=1, none=True)))


def _stack(observations: Sequence[Any]) -> Any:
    """Stack per-copy observations into one batch (dict observations key by key)."""
    first = observations[0]
    if isinstance(first, dict):
        return {k: np.stack([np.asarray(o[k]) for o in observations]) for k in first}
    return np.stack([np.asarray(o) for o in observations])


def _pose(info: dict[str, Any], where: str) -> npt.NDArray[np.float64]:
    if "pose" not in info:
        raise ValueError(
            f"env must put the ground-truth pose in info['pose'] after {where} (the sensorimotor "
            "protocol, see embedding.protocol); it is missing."
        )
    return np.asarray(info["pose"], dtype=np.float64).reshape(-1)


def _check_starts(starts: Any) -> npt.NDArray[np.float64]:
    s = np.asarray(starts, dtype=np.float64)
    if s.ndim == 1:
        s = s[:, None]
    if s.ndim != 2:
        raise ValueError(f"starts must be an array of shape (n_starts, d_pose); got {s.shape}.")
    if s.shape[0] == 0:
        raise ValueError("starts is empty: there are no trajectories to roll out.")
    if not np.all(np.isfinite(s)):
        raise ValueError("starts must be finite; got NaN or inf.")
    return s


#: Wrappers that ``gym.make`` adds and that change neither observations, actions nor dynamics:
#: an env wrapped only in these may be stepped through ``env.unwrapped``'s batch protocol.
BOOKKEEPING_WRAPPERS = ("TimeLimit", "OrderEnforcing", "PassiveEnvChecker")


def _is_a(wrapper: Any, names: tuple[str, ...]) -> bool:
    """Whether ``wrapper`` is one of gymnasium's ``names`` or a subclass of one.

    By name along the MRO, because rl-baselines3-zoo replaces ``gymnasium.wrappers.TimeLimit``
    with its ``PatchedTimeLimit`` subclass on import (which truncates at the same step).
    """
    return any(c.__name__ in names for c in type(wrapper).__mro__)


def _batch_chain(env: Any, base: Any) -> list[Any] | None:
    """Return the observation transforms between ``base`` and ``env``, or None (no batching).

    The batch protocol applies when ``base`` offers it and every wrapper in between is one of
    gymnasium's bookkeeping wrappers (:data:`BOOKKEEPING_WRAPPERS`) or a stateless observation
    wrapper with an ``observation_batch`` method (the evaluation env's mirrors of SB3's
    ``VecTransposeImage`` and ``VecNormalize``, :mod:`embedding.eval_env`), whose
    ``observation_batch`` is returned, innermost first, to apply to every batch of observations.
    """
    if not (
        callable(getattr(base, "reset_batch", None)) and callable(getattr(base, "step_batch", None))
    ):
        return None
    transforms = []
    e = env
    while e is not base:
        if not hasattr(e, "env"):
            return None
        batch_fn = getattr(type(e), "observation_batch", None)
        if callable(batch_fn):
            transforms.append(e.observation_batch)
        elif not _is_a(e, BOOKKEEPING_WRAPPERS):
            return None
        e = e.env
    return transforms[::-1]


def _bookkeeping_only(env: Any, base: Any) -> bool:
    """Whether ``env`` wraps ``base`` in nothing but :data:`BOOKKEEPING_WRAPPERS`."""
    e = env
    while e is not base:
        if not _is_a(e, BOOKKEEPING_WRAPPERS) or not hasattr(e, "env"):
            return False
        e = e.env
    return True


def _time_limit(env: Any) -> int | None:
    """Return the limit of the ``TimeLimit`` wrapper in ``env``'s chain, if any."""
    e = env
    while hasattr(e, "env"):
        if _is_a(e, ("TimeLimit",)):
            return int(e._max_episode_steps)
        e = e.env
    return None


class _Copies:
    """One ``copy.deepcopy`` of the env per trajectory, stepped one by one."""

    def __init__(self, env: Any, starts: npt.NDArray[np.float64], seeds: npt.NDArray[Any]):
        # gymnasium's PassiveEnvChecker (in every gym.make) checks the first reset and the first
        # step of the env it wraps: copies of an env never reset would each repeat both checks
        # (on PointMaze about 3 ms a copy, a dozen of its steps). So the copies are made from one
        # copy that was reset and stepped once: the checks run once per rollout. Every copy is
        # reset with its own seed and start before it is used, so nothing else carries over.
        template = copy.deepcopy(env)
        template.reset(seed=int(seeds[0]), options={"start": starts[0]})
        template.step(template.action_space.sample())
        self.copies = [copy.deepcopy(template) for _ in range(len(starts))]
        template.close()
        self.obs: list[Any] = []
        poses, success = [], []
        for e, start, seed in zip(self.copies, starts, seeds, strict=True):
            o, info = e.reset(seed=int(seed), options={"start": start})
            self.obs.append(o)
            poses.append(_pose(info, "reset"))
            success.append(bool(info.get("is_success", False)))
        self.reset_poses = np.array(poses)
        self.poses = self.reset_poses.copy()  # the current pose of every copy
        self.reset_success = np.array(success, dtype=bool)

    def observations(self, ask: npt.NDArray[np.int64]) -> Any:
        return _stack([self.obs[i] for i in ask])

    def step(self, active: npt.NDArray[np.int64], actions: npt.NDArray[Any]) -> tuple[Any, ...]:
        n = len(active)
        poses, rewards = [], np.zeros(n)
        ended, done = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        success = np.zeros(n, dtype=bool)
        for j, i in enumerate(active.tolist()):
            o, r, terminated, truncated, info = self.copies[i].step(actions[j])
            self.obs[i] = o
            poses.append(_pose(info, "step"))
            rewards[j] = float(r)
            ended[j] = bool(terminated)
            done[j] = bool(terminated or truncated)
            success[j] = bool(info.get("is_success", False))
        self.poses[active] = poses
        return np.array(poses), rewards, ended, done, success

    def close(self) -> None:
        for e in self.copies:
            e.close()


class _Batched:
    """Every trajectory as a pose and a step count, stepped by ``base.step_batch`` at once."""

    def __init__(
        self, base: Any, starts: npt.NDArray[np.float64], transforms: list[Any] | None = None
    ) -> None:
        self.base = base
        self.transforms = transforms or []
        obs, poses, success = base.reset_batch(starts)
        self.obs = self._observe(obs)
        self.poses = np.asarray(poses, dtype=np.float64).reshape(len(starts), -1)
        self.elapsed = np.zeros(len(starts), dtype=np.int64)
        self.reset_poses = self.poses.copy()
        self.reset_success = np.asarray(success, dtype=bool)

    def observations(self, ask: npt.NDArray[np.int64]) -> Any:
        return self.obs[ask]

    def step(self, active: npt.NDArray[np.int64], actions: npt.NDArray[Any]) -> tuple[Any, ...]:
        obs, poses, rewards, terminated, truncated, success = self.base.step_batch(
            self.poses[active], actions, self.elapsed[active]
        )
        self.obs[active] = self._observe(obs)
        poses = np.asarray(poses, dtype=np.float64).reshape(len(active), -1)
        self.poses[active] = poses
        self.elapsed[active] += 1
        ended = np.asarray(terminated, dtype=bool)
        done = ended | np.asarray(truncated, dtype=bool)
        rewards = np.asarray(rewards, dtype=np.float64)
        return poses, rewards, ended, done, np.asarray(success, dtype=bool)

    def _observe(self, obs: Any) -> npt.NDArray[Any]:
        """Return the base env's batch of observations through the wrappers' transforms."""
        for transform in self.transforms:
            obs = transform(obs)
        return np.asarray(obs)

    def close(self) -> None:
        pass


#: Threads torch may use for the policy's forward passes during a rollout (restored after;
#: :mod:`embedding._threads` says why one).
ROLLOUT_TORCH_THREADS = 1


@dataclass
class _Steps:
    """What the step loop recorded: per step, which trajectories moved, how, and where to."""

    who: list[npt.NDArray[np.int64]] = field(default_factory=list)
    actions: list[npt.NDArray[Any]] = field(default_factory=list)
    before: list[npt.NDArray[np.float64]] = field(default_factory=list)
    poses: list[npt.NDArray[np.float64]] = field(default_factory=list)


def _step_loop(
    policy: Any,
    envs: _Copies | _Batched,
    cap: int,
    gamma: float,
    deterministic: bool,
) -> tuple[_Steps, tuple[npt.NDArray[Any], ...]]:
    """Ask the policy once per step for all unfinished trajectories; step them; record.

    Returns the steps and, per trajectory, (returns, scores, reached, terminated): terminated is
    True where the episode ended by termination (not truncation or the cap) or began on the goal.
    """
    n = len(envs.reset_success)
    reached = envs.reset_success.copy()
    done = reached.copy()
    terminated = reached.copy()
    returns, scores = np.zeros(n), np.zeros(n)
    steps = _Steps()
    state: Any = None
    recurrent = False
    episode_start = np.ones(n, dtype=bool)
    for t in range(cap):
        active = np.flatnonzero(~done)
        if active.size == 0:
            break
        # The first call asks every copy: a recurrent policy's state then has a row per copy.
        ask = np.arange(n) if recurrent or t == 0 else active
        batch_actions, state = policy.predict(
            envs.observations(ask),
            state=state,
            episode_start=episode_start[ask],
            deterministic=deterministic,
        )
        if t == 0:
            recurrent = state is not None
        episode_start[:] = False
        batch_actions = np.asarray(batch_actions)
        taken = batch_actions if len(ask) == len(active) else batch_actions[~done[ask]]
        steps.before.append(envs.poses[active].copy())
        poses, rewards, ended, finished, success = envs.step(active, taken)
        steps.who.append(active)
        steps.actions.append(taken)
        steps.poses.append(poses)
        returns[active] += rewards
        scores[active] += gamma**t * rewards
        done[active] = finished
        terminated[active] = ended
        reached[active[finished]] = success[finished]
    envs.close()
    return steps, (returns, scores, reached, terminated)


def _group(
    who: npt.NDArray[np.int64], values: npt.NDArray[Any], n: int
) -> tuple[list[npt.NDArray[Any]], npt.NDArray[np.int64]]:
    """Split per-step ``values`` into one array per trajectory, in time order."""
    order = np.argsort(who, kind="stable")
    counts = np.bincount(who, minlength=n)
    return np.split(values[order], np.cumsum(counts)[:-1]), counts


def _assemble(
    steps: _Steps,
    envs: _Copies | _Batched,
    env: Any,
    base: Any,
    shape: tuple[int, int],
    sums: tuple[npt.NDArray[Any], ...],
    gamma: float,
) -> Trajectories:
    """Trajectories from the recorded steps (motor vectors asked once for all actions)."""
    n = shape[0] * shape[1]
    if steps.who:
        who = np.concatenate(steps.who)
        flat_actions = np.concatenate(steps.actions)
        step_poses = np.concatenate(steps.poses)
        motor = motor_of(base, flat_actions, np.concatenate(steps.before), step_poses)
    else:  # every start on the goal: ask one action's motor vector for its dimension only
        who = np.zeros(0, dtype=np.int64)
        flat_actions = np.zeros((0, *env.action_space.shape), dtype=env.action_space.dtype)
        probe = np.asarray(copy.deepcopy(env.action_space).sample())[None]
        here = envs.reset_poses[:1]
        motor = np.zeros((0, motor_of(base, probe, here, here).shape[1]))
        step_poses = np.zeros((0, envs.reset_poses.shape[1]))
    actions, lengths = _group(who, flat_actions, n)
    motors, _ = _group(who, motor, n)
    everyone = np.arange(n)
    poses, _ = _group(
        np.concatenate([everyone, who]), np.concatenate([envs.reset_poses, step_poses]), n
    )
    n_samples = shape[1]

    def grid(values: list[Any]) -> list[list[Any]]:
        return [values[i * n_samples : (i + 1) * n_samples] for i in range(shape[0])]

    returns, scores, reached, terminated = sums
    return Trajectories(
        starts=envs.reset_poses[::n_samples].copy(),
        actions=grid(actions),
        motor=grid(motors),
        poses=grid(poses),
        returns=returns.reshape(shape),
        scores=scores.reshape(shape),
        lengths=lengths.astype(np.int64).reshape(shape),
        reached=reached.reshape(shape),
        score_discount=gamma,
        d_motor=int(motor.shape[1]),
        terminated=terminated.reshape(shape),
    )


def rollout(
    policy: Policy,
    env: Any,
    starts: npt.ArrayLike | None = None,
    *,
    n_samples: int = 1,
    deterministic: bool = True,
    max_steps: int | None = None,
    seed: int | None = None,
    n_starts: int | None = None,
    batch: bool | None = None,
) -> Trajectories:
    """Roll ``policy`` out from each start pose until the goal or the step cap, batched.

    Parameters
    ----------
    policy : Policy
        Anything with SB3's ``predict(obs_batch, state, episode_start, deterministic)``.
        Non-recurrent policies (``state`` stays None) are asked about the unfinished copies
        only; a recurrent one (``state`` not None, e.g. sb3-contrib's ``RecurrentPPO``) about
        every copy at every step, so that its state rows keep their order (finished copies'
        actions are ignored).
    env : gymnasium.Env
        Offers the sensorimotor protocol on ``env.unwrapped`` (:mod:`embedding.protocol`).
        It is copied, never stepped itself (``evaluation_starts`` may use its ``np_random``
        when ``starts`` is None and ``seed`` is None).
    starts : array-like of shape (n_starts, d_pose), optional
        Start poses; default :func:`embedding.protocol.draw_starts` ``(env, n_starts, seed)``.
    n_samples : int, default=1
        Trajectories per start (for stochastic policies or dynamics).
    deterministic : bool, default=True
        Passed to ``predict``.
    max_steps : int, optional
        Step cap; default ``env.spec.max_episode_steps``, else ``env.unwrapped.max_steps`` (an
        env that counts its own steps, as RovingEye), else 100. The env's own truncation ends a
        trajectory too.
    seed : int, optional
        Seeds the rollout's Generator, which draws every copy's reset seed (and the default
        starts' sample).
    n_starts : int, optional
        Passed to ``evaluation_starts`` when ``starts`` is None.
    batch : bool, optional
        Step all trajectories through ``env.unwrapped``'s batch protocol
        (``reset_batch``/``step_batch``, :mod:`embedding.protocol`) instead of one env copy per
        trajectory: no copies, and the same trajectories. None (default): when the env offers it
        and is wrapped in nothing but gymnasium's bookkeeping wrappers
        (:data:`BOOKKEEPING_WRAPPERS`); True: required (``ValueError`` otherwise); False: copies.

    Returns
    -------
    Trajectories

    Raises
    ------
    ValueError
        An env without the protocol (naming what it lacks), no starts, a bad ``n_samples`` or
        ``max_steps``, or a missing ``info["pose"]``.
    """
    base = check_sensorimotor_env(env)
    use_batch, transforms = _check_rollout(policy, env, base, n_samples, batch)
    cap = resolve_max_steps(env, max_steps)
    rng = np.random.default_rng(seed)
    if starts is None:  # drawn from the rollout's own generator, which then seeds the resets
        starts = draw_starts(env, n_starts, rng if seed is not None else None)
    start_poses = _check_starts(starts)
    shape = (start_poses.shape[0], int(n_samples))
    every = np.repeat(start_poses, n_samples, axis=0)
    gamma = float(getattr(base, "score_discount", 1.0))
    envs, cap = _steppers(env, base, every, cap, rng, transforms if use_batch else None)
    with torch_threads(ROLLOUT_TORCH_THREADS):
        steps, sums = _step_loop(policy, envs, cap, gamma, deterministic)
    return _assemble(steps, envs, env, base, shape, sums, gamma)


def _steppers(
    env: Any,
    base: Any,
    every: npt.NDArray[np.float64],
    cap: int,
    rng: np.random.Generator,
    transforms: list[Any] | None,
) -> tuple[_Copies | _Batched, int]:
    """Return what steps the trajectories (batched when ``transforms`` is not None) and the cap.

    Where the wrappers change nothing but the time limit, ``base`` itself is stepped (or its
    copies), capped where the TimeLimit would truncate, sparing every step their calls.
    """
    bookkeeping = _bookkeeping_only(env, base)
    if transforms is not None or bookkeeping:
        limit = _time_limit(env)
        cap = cap if limit is None else min(cap, limit)
    if transforms is not None:
        return _Batched(base, every, transforms), cap
    seeds = rng.integers(0, 2**63 - 1, size=len(every))
    return _Copies(base if bookkeeping else env, every, seeds), cap


def _check_rollout(
    policy: Policy, env: Any, base: Any, n_samples: Any, batch: bool | None
) -> tuple[bool, list[Any] | None]:
    """Validate :func:`rollout`'s policy, ``n_samples`` and ``batch``.

    Returns whether to batch and the wrappers' observation transforms (:func:`_batch_chain`).
    """
    if not callable(getattr(policy, "predict", None)):
        raise TypeError(
            f"policy must have a predict(observation, state, episode_start, deterministic) "
            f"method (SB3's interface); got {type(policy).__name__}."
        )
    if not isinstance(n_samples, (int, np.integer)) or isinstance(n_samples, bool) or n_samples < 1:
        raise ValueError(f"n_samples must be an int >= 1; got {n_samples!r}.")
    transforms = _batch_chain(env, base)
    capable = transforms is not None
    if batch is True and not capable:
        raise ValueError(
            "batch=True needs an env whose unwrapped env has reset_batch and step_batch and whose "
            f"wrappers are only {BOOKKEEPING_WRAPPERS}; {type(env).__name__} is not."
        )
    return capable and batch is not False, transforms
