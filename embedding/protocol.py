"""The two protocols through which :mod:`embedding` talks to environments and policies.

``embedding`` imports neither ``envs`` nor ``agents``: any environment that offers the
:class:`SensorimotorEnv` protocol on ``env.unwrapped`` and any object with SB3's batched
``predict`` (:class:`Policy`) can be measured.

Sensorimotor environment (on ``env.unwrapped``, duck-typed)
------------------------------------------------------------
Required:

- ``reset(options={"start": pose})`` starts the agent at ``pose``; ``reset`` and ``step`` put the
  ground-truth pose in ``info["pose"]`` (float array of shape ``(d_pose,)``). The pose is for
  measuring only and never part of the observation.
- ``motor_vectors(actions) -> ndarray of shape (n, d_motor)``: the motor vector of each action of
  a batch (discrete: a table look-up of commanded displacements; continuous: the displacement
  that the action commands). DTW uses them as its local cost.
- ``evaluation_starts(n=None, rng=None) -> ndarray of shape (n_starts, d_pose)``: the default
  start poses (GridWorld: every free non-goal cell; RovingEye: ``n`` poses sampled in the goal's
  region of attraction).
- Reaching the perceptual goal is ``terminated=True`` with ``info["is_success"] = True``.

Optional:

- ``score_discount: float`` (default 1.0): a trajectory's *score* is
  ``sum_t score_discount**t * r_t``.
- ``shortest_path_lengths(starts) -> ndarray of int, shape (n,)``: for policy optimality.
- ``max_steps: int``: the episode limit of an env that counts its own steps (no
  ``max_episode_steps`` in its spec); rollouts then cap at it instead of 100.
- ``reset_batch`` and ``step_batch``: the batch protocol below.
- ``motor_from_poses(before, after) -> ndarray of shape (n, d_motor)``: motor vectors from the
  poses before and after each step, for action sets whose effect depends on the pose (turn /
  forward). Where present, rollouts use it instead of ``motor_vectors`` (see :func:`motor_of`),
  and ``motor_vectors`` need not answer.
- ``guesses_success: bool``: True when ``info["is_success"]`` is inferred by a default rule
  rather than known (the adapter without ``is_success``); a report in which trajectories
  terminate but none succeeds then warns.

Rollouts step one copy of the environment per start (``copy.deepcopy``), so an environment that
holds large read-only data should share it between copies (keep it in an object whose
``__deepcopy__`` returns itself).

Batch protocol (optional; GridWorld and RovingEye offer it)
-----------------------------------------------------------
An environment whose whole episode state is its pose and its step count, with deterministic
dynamics, can step many agents at once and spare the rollout its copies (at 100,000 starts the
copies and their per-step Python calls are most of the cost):

- ``reset_batch(starts) -> (observations, poses, success)``: for ``starts`` of shape
  ``(n, d_pose)``, exactly what ``reset(options={"start": starts[i]})`` returns for each ``i``,
  stacked: the observations as one batch (first axis ``n``), ``info["pose"]`` as ``poses`` of
  shape ``(n, d_pose)`` and ``info["is_success"]`` as a bool array.
- ``step_batch(poses, actions, elapsed) -> (observations, poses, rewards, terminated,
  truncated, success)``: for agents at ``poses`` (as the env reported them) that have taken
  ``elapsed`` steps (int array; for an env that truncates itself), exactly what ``step(actions[i])``
  returns from each agent's state: arrays of length ``n``, the observations as one batch.

:func:`embedding.rollouts.rollout` uses it when ``env.unwrapped`` has both methods and the env is
wrapped in nothing but gymnasium's bookkeeping wrappers (``TimeLimit``, ``OrderEnforcing``,
``PassiveEnvChecker``: any other wrapper could change observations or actions, so the copies are
used); the ``TimeLimit``'s limit caps the steps as it would have. "Exactly" is checked by the
tests: the same trajectories, bit for bit, as stepping one copy per start.

Policy
------
Anything with ``predict(observation, state=None, episode_start=None, deterministic=False) ->
(actions, state)`` that takes a batch of observations: Stable-Baselines3 models, ``LSPI`` and the
scripted policies all qualify.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

REQUIRED_METHODS = ("reset", "step", "motor_vectors", "evaluation_starts")


@runtime_checkable
class Policy(Protocol):
    """SB3's prediction interface, on batches."""

    def predict(
        self,
        observation: Any,
        state: tuple[npt.NDArray[Any], ...] | None = None,
        episode_start: npt.NDArray[np.bool_] | None = None,
        deterministic: bool = False,
    ) -> tuple[Any, tuple[npt.NDArray[Any], ...] | None]:
        """Actions for a batch of observations."""
        ...


@runtime_checkable
class SensorimotorEnv(Protocol):
    """What :mod:`embedding` needs from ``env.unwrapped`` (see the module docstring)."""

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start an episode; ``options["start"]`` is a pose."""
        ...

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        """Act once; ``info`` has ``"pose"`` and ``"is_success"``."""
        ...

    def motor_vectors(self, actions: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Motor vector of each action, shape (n, d_motor)."""
        ...

    def evaluation_starts(
        self, n: int | None = None, rng: np.random.Generator | None = None
    ) -> npt.NDArray[np.float64]:
        """Default start poses, shape (n_starts, d_pose)."""
        ...


def motor_of(
    base: Any, actions: npt.ArrayLike, before: npt.ArrayLike, after: npt.ArrayLike
) -> npt.NDArray[np.float64]:
    """Motor vectors of ``n`` steps: ``base.motor_from_poses`` where offered, else the table.

    Parameters
    ----------
    base : the unwrapped sensorimotor env
    actions : array-like of shape (n, ...)
    before, after : array-like of shape (n, d_pose)
        The poses before and after each step.

    Returns
    -------
    ndarray of shape (n, d_motor)
    """
    n = len(np.asarray(before))
    from_poses = getattr(base, "motor_from_poses", None)
    if callable(from_poses):
        out = from_poses(np.asarray(before, np.float64), np.asarray(after, np.float64))
    else:
        out = base.motor_vectors(actions)
    return np.asarray(out, dtype=np.float64).reshape(n, -1)


def draw_starts(
    env: Any, n: int | None = None, seed: int | np.random.Generator | None = None
) -> npt.NDArray[np.float64]:
    """Draw the env's evaluation starts with ``seed``: the one seeded start draw.

    ``env.unwrapped.evaluation_starts(n, rng=np.random.default_rng(seed))``, which the callback,
    :func:`embedding.rollouts.rollout`, the baselines, the suite and the reproductions all call,
    so that one seed gives the same starts to every method measured on them.

    Parameters
    ----------
    env : gymnasium.Env
        Offers the sensorimotor protocol (checked, :func:`check_sensorimotor_env`).
    n : int, optional
        How many starts (None: the env's default, e.g. every free cell of a GridWorld).
    seed : int or numpy.random.Generator, optional
        Seeds the draw; a Generator is drawn from (and advanced) as it is. None: the env's own
        ``np_random`` draws, as ``evaluation_starts(n)`` does.

    Returns
    -------
    ndarray of shape (n_starts, d_pose)
    """
    base = check_sensorimotor_env(env)
    rng = None if seed is None else np.random.default_rng(seed)
    return np.asarray(base.evaluation_starts(n, rng=rng), dtype=np.float64)


def check_sensorimotor_env(env: Any) -> Any:
    """Return ``env.unwrapped`` if it offers the protocol; else say what it lacks (``ValueError``).

    Parameters
    ----------
    env : gymnasium.Env
        A (possibly wrapped) environment.

    Returns
    -------
    The unwrapped environment.
    """
    base = getattr(env, "unwrapped", env)
    missing = [m for m in REQUIRED_METHODS if not callable(getattr(base, m, None))]
    if missing:
        raise ValueError(
            f"env must offer the sensorimotor protocol (see embedding.protocol); "
            f"{type(base).__name__} lacks {', '.join(missing)}. Wrap it with an adapter that "
            "provides them."
        )
    return base
