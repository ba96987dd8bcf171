"""Batched rollouts of a policy from many start poses: one ``predict`` call per time step.

Each start (and each sample of it) gets its own ``copy.deepcopy`` of the environment, reset with
``reset(seed=<drawn from the rollout's Generator>, options={"start": pose})``. At every time step
the observations of all unfinished copies are stacked into one batch and the policy is asked
once; a copy stops when its episode terminates (the goal, ``info["is_success"]``), is truncated
(the env's own time limit) or reaches the step cap. A trajectory that never reaches the goal is
kept and flagged in ``Trajectories.reached``.

An environment that offers the batch protocol (``reset_batch``/``step_batch``,
:mod:`embedding.protocol`; GridWorld and RovingEye do) is not copied at all: every trajectory is
a pose and a step count, and one ``step_batch`` call per time step moves all unfinished ones, with
the same trajectories as the copies would give. The step loop records, per step, which
trajectories moved, their actions and their new poses; the trajectories are assembled from those
records at the end (one ``motor_vectors`` call for all actions).

The sequence handed to trajectory distances
-------------------------------------------
:meth:`Trajectories.sequences` returns, per trajectory, the motor vectors of the actions taken
followed by **one zero motor vector**: the agent standing still where its rollout ends (at the
goal, unless flagged). So a start on the goal has the sequence ``[0]``, and DTW between it and any
other trajectory is that trajectory's motor path length (the sum of its motor-vector norms); no
sequence is empty. Every distance of :mod:`embedding.distances` receives sequences in this form.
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
from smembed.embedding.protocol import Policy, check_sensorimotor_env, motor_of

__all__ = ["RandomPolicy", "Trajectories", "resolve_max_steps", "rollout"]

#: Step cap when neither ``max_steps``, ``env.spec.max_episode_steps`` nor
#: ``env.unwrapped.max_steps`` gives one.
DEFAULT_MAX_STEPS = 100


@dataclass(frozen=True)
class Trajectories:
    """Rollouts of one policy from ``n_starts`` start poses, ``n_samples`` times each.

    Per-trajectory lists are indexed ``[start][sample]``; per-trajectory scalars are arrays of
    shape ``(n_starts, n_samples)``.

    Attributes
    ----------
    starts : ndarray of shape (n_starts, d_pose)
        The ground-truth pose of each start, as the env reported it in ``reset``'s
        ``info["pose"]`` (sample 0).
    actions : list of list of ndarray
        The actions taken, shape ``(length,)`` (discrete) or ``(length, *action_shape)``.
    motor : list of list of ndarray of shape (length, d_motor)
        ``env.unwrapped.motor_vectors`` of those actions (without the terminal zero; see
        :meth:`sequences`).
    poses : list of list of ndarray of shape (length + 1, d_pose)
        ``info["pose"]`` after ``reset`` and after every step.
    returns, scores : ndarray of shape (n_starts, n_samples)
        Sum of rewards, and ``sum_t score_discount**t * r_t`` (``t`` from 0).
    lengths : ndarray of int, shape (n_starts, n_samples)
        Number of actions taken.
    reached : ndarray of bool, shape (n_starts, n_samples)
        Whether the goal was reached (``info["is_success"]``; at ``reset`` for a start on it).
    score_discount : float
        The env's ``score_discount`` (1.0 when it has none).
    d_motor : int
        Motor-vector dimension.
    terminated : ndarray of bool, shape (n_starts, n_samples), optional
        Whether the episode ended by termination (the goal or another terminal state; not the
        env's truncation or the step cap).
    """

    starts: npt.NDArray[np.float64]
    actions: list[list[npt.NDArray[Any]]]
    motor: list[list[npt.NDArray[np.float64]]]
    poses: list[list[npt.NDArray[np.float64]]]
    returns: npt.NDArray[np.float64]
    scores: npt.NDArray[np.float64]
    lengths: npt.NDArray[np.int64]
    reached: npt.NDArray[np.bool_]
    score_discount: float = 1.0
    d_motor: int = field(default=0)
    terminated: npt.NDArray[np.bool_] | None = None

    @property
    def n_starts(self) -> int:
        """Number of start poses."""
        return int(self.starts.shape[0])

    @property
    def n_samples(self) -> int:
        """Number of trajectories per start."""
        return int(self.lengths.shape[1])

    def sequences(self, sample: int = 0) -> list[npt.NDArray[np.float64]]:
        """Motor-vector sequences of one sample per start, each ending with one zero vector.

        Parameters
        ----------
        sample : int, default=0
            Which sample of every start.

        Returns
        -------
        list of ndarray of shape (length_i + 1, d_motor)
            One per start, in start order (see the module docstring).
        """
        if not 0 <= sample < self.n_samples:
            raise ValueError(f"sample must be in [0, {self.n_samples - 1}]; got {sample!r}.")
        zero = np.zeros((1, self.d_motor))
        return [np.vstack([m[sample], zero]) for m in self.motor]

    def best(self) -> Trajectories:
        """Keep, per start, the sample with the highest score (the paper's epsilon-gradient).

        Ties go to a sample that reached the goal, then to the shortest, then to the first.

        Returns
        -------
        Trajectories
            With ``n_samples == 1``.
        """
        # One lexsort along the samples of every start; it is stable, so equal keys keep the
        # first sample.
        order = np.lexsort((self.lengths, ~self.reached, -self.scores), axis=1)
        return self.select(order[:, 0])

    def select(self, samples: npt.ArrayLike) -> Trajectories:
        """Keep one given sample per start.

        Parameters
        ----------
        samples : array-like of int, shape (n_starts,)

        Returns
        -------
        Trajectories
            With ``n_samples == 1``.
        """
        idx = np.asarray(samples, dtype=np.int64).reshape(-1)
        if idx.shape != (self.n_starts,) or np.any((idx < 0) | (idx >= self.n_samples)):
            raise ValueError(
                f"samples must hold one index in [0, {self.n_samples - 1}] per start "
                f"({self.n_starts}); got {idx!r}."
            )
        rows = np.arange(self.n_starts)
        return Trajectories(
            starts=self.starts,
            actions=[[a[j]] for a, j in zip(self.actions, idx, strict=True)],
            motor=[[m[j]] for m, j in zip(self.motor, idx, strict=True)],
            poses=[[p[j]] for p, j in zip(self.poses, idx, strict=True)],
            returns=self.returns[rows, idx][:, None],
            scores=self.scores[rows, idx][:, None],
            lengths=self.lengths[rows, idx][:, None],
            reached=self.reached[rows, idx][:, None],
            score_discount=self.score_discount,
            d_motor=self.d_motor,
            terminated=None if self.terminated is None else self.terminated[rows, idx][:, None],
        )


class RandomPolicy:
    """A random walk: uniformly random actions, through SB3's batched ``predict``.

    ``Discrete`` and bounded ``Box`` action spaces are drawn in one vectorised call from the
    policy's own generator; any other space is sampled through a seeded copy of it (the caller's
    space is left alone).

    Parameters
    ----------
    action_space : gymnasium.spaces.Space
        Space to draw from (a ``Box`` must be bounded).
    seed : int, optional
        Seed of the policy's own generator.
    observation_space : gymnasium.spaces.Space, optional
        If given, a single observation of this shape gets a single action back (as SB3 does);
        otherwise the first axis of the observation is always the batch.
    """

    def __init__(
        self,
        action_space: Any,
        seed: int | None = None,
        observation_space: Any | None = None,
    ) -> None:
        from gymnasium import spaces

        if isinstance(action_space, spaces.Box) and not action_space.is_bounded("both"):
            raise ValueError(f"action_space must be bounded; got {action_space}.")
        if not isinstance(action_space, spaces.Space):
            raise TypeError(f"action_space must be a gymnasium space; got {action_space!r}.")
        self.action_space = action_space
        self.observation_space = observation_space
        self._rng = np.random.default_rng(seed)
        self._space = copy.deepcopy(action_space)
        self._space.seed(int(self._rng.integers(2**31)))

    def sample(self, n: int) -> npt.NDArray[Any]:
        """Draw ``n`` actions; shape (n,) for ``Discrete``, (n, *shape) for ``Box``."""
        from gymnasium import spaces

        space = self.action_space
        if isinstance(space, spaces.Discrete):
            return self._rng.integers(space.start, space.start + space.n, size=n)
        if isinstance(space, spaces.Box):
            return self._rng.uniform(space.low, space.high, size=(n, *space.shape)).astype(
                space.dtype
            )
        return np.stack([np.asarray(self._space.sample()) for _ in range(n)])

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[npt.NDArray[Any], None]:
        """One random action per observation of the batch (``deterministic`` has no effect)."""
        if isinstance(observation, dict):
            n, single = len(observation[next(iter(observation))]), False
        else:
            obs = np.asarray(observation)
            shape = None if self.observation_space is None else self.observation_space.shape
            single = shape is not None and obs.shape == tuple(shape)
            n = 1 if single else len(obs)
        actions = self.sample(n)
        return (actions[0] if single else actions), None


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


def _batch_capable(env: Any, base: Any) -> bool:
    """Whether ``rollout`` may use ``base``'s batch protocol for ``env``."""
    if not (
        callable(getattr(base, "reset_batch", None)) and callable(getattr(base, "step_batch", None))
    ):
        return False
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
        self.copies = [copy.deepcopy(env) for _ in range(len(starts))]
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

    def __init__(self, base: Any, starts: npt.NDArray[np.float64]) -> None:
        self.base = base
        obs, poses, success = base.reset_batch(starts)
        self.obs = np.asarray(obs)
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
        self.obs[active] = obs
        poses = np.asarray(poses, dtype=np.float64).reshape(len(active), -1)
        self.poses[active] = poses
        self.elapsed[active] += 1
        ended = np.asarray(terminated, dtype=bool)
        done = ended | np.asarray(truncated, dtype=bool)
        rewards = np.asarray(rewards, dtype=np.float64)
        return poses, rewards, ended, done, np.asarray(success, dtype=bool)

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
        Start poses; default ``env.unwrapped.evaluation_starts(n=n_starts, rng=...)``.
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
    if not callable(getattr(policy, "predict", None)):
        raise TypeError(
            f"policy must have a predict(observation, state, episode_start, deterministic) "
            f"method (SB3's interface); got {type(policy).__name__}."
        )
    if not isinstance(n_samples, (int, np.integer)) or isinstance(n_samples, bool) or n_samples < 1:
        raise ValueError(f"n_samples must be an int >= 1; got {n_samples!r}.")
    use_batch = _batch_capable(env, base)
    if batch is True and not use_batch:
        raise ValueError(
            "batch=True needs an env whose unwrapped env has reset_batch and step_batch and whose "
            f"wrappers are only {BOOKKEEPING_WRAPPERS}; {type(env).__name__} is not."
        )
    use_batch = use_batch and batch is not False
    cap = resolve_max_steps(env, max_steps)
    rng = np.random.default_rng(seed)
    if starts is None:
        starts = base.evaluation_starts(n=n_starts, rng=rng if seed is not None else None)
    start_poses = _check_starts(starts)
    shape = (start_poses.shape[0], int(n_samples))
    every = np.repeat(start_poses, n_samples, axis=0)
    gamma = float(getattr(base, "score_discount", 1.0))
    envs: _Copies | _Batched
    if use_batch:
        limit = _time_limit(env)
        cap = cap if limit is None else min(cap, limit)
        envs = _Batched(base, every)
    else:
        envs = _Copies(env, every, rng.integers(0, 2**63 - 1, size=len(every)))
    with torch_threads(ROLLOUT_TORCH_THREADS):
        steps, sums = _step_loop(policy, envs, cap, gamma, deterministic)
    return _assemble(steps, envs, env, base, shape, sums, gamma)
