"""Give a foreign gymnasium environment the sensorimotor protocol, so it can be measured.

An adapted env is an ordinary gymnasium env: register a function that returns one and
``gym.make(id)`` builds it (``gym.make`` sets the adapter's ``spec``), gymnasium's and SB3's
``check_env`` accept it, the wrapped env's own step limit and seeding are kept, and it reaches
``smembed train --env``, the callback's ``eval_env`` and rl-baselines3-zoo like any other id.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt

__all__ = ["SensorimotorAdapter", "pose_change"]


def pose_change(
    periods: Mapping[int, float] | None = None,
) -> Callable[[npt.NDArray[np.float64], npt.NDArray[np.float64]], npt.NDArray[np.float64]]:
    """Motor vectors from the pose change of each step, for egocentric action sets.

    With actions such as *turn left, turn right, forward* (MiniGrid) no table of
    displacements per action exists: what *forward* does depends on the heading. The motor
    vector of a step is then ``after - before``, with periodic pose components (a heading)
    wrapped into ``[-period / 2, period / 2)``.

    Parameters
    ----------
    periods : mapping of int to float, optional
        Pose component -> its period (MiniGrid's direction ``{2: 4}``; an angle ``{2: 2 * pi}``).

    Returns
    -------
    callable ``(before, after) -> ndarray of shape (n, d_pose)``
        For :class:`SensorimotorAdapter`'s ``pose_motor``.
    """
    wrap = {int(k): float(v) for k, v in (periods or {}).items()}
    for k, v in wrap.items():
        if k < 0 or not v > 0:
            raise ValueError(
                f"periods must map pose components (>= 0) to positive periods; got {k}: {v}."
            )

    def motor(
        before: npt.NDArray[np.float64], after: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        delta = np.asarray(after, dtype=np.float64) - np.asarray(before, dtype=np.float64)
        for k, period in wrap.items():
            delta[:, k] = (delta[:, k] + period / 2) % period - period / 2
        return delta

    return motor


class SensorimotorAdapter(gym.Wrapper[Any, Any, Any, Any]):
    """Wrap an environment that lacks the sensorimotor protocol (:mod:`embedding.protocol`).

    The adapter is what ``env.unwrapped`` returns for everything stacked on top of it (its own
    ``unwrapped`` is itself), so :func:`embedding.evaluate` finds the protocol there; the wrapped
    environment stays reachable as ``adapter.env``. ``gym.make`` may set its ``spec``; its
    ``max_steps`` is the wrapped env's step limit (its spec's ``max_episode_steps``, else its own
    ``max_steps``, as MiniGrid's), so rollouts cap where the wrapped env truncates.

    Parameters
    ----------
    env : gymnasium.Env
        The foreign environment.
    pose : callable ``(env) -> array-like of shape (d_pose,)``
        Ground-truth pose of the wrapped env's current state (for measuring only).
    set_start : callable ``(env, pose) -> observation``
        Put the wrapped env (just reset) at ``pose`` and return the observation there. Not
        needed with ``start_in_reset``.
    motor_vectors : callable ``(actions) -> array of shape (n, d_motor)``, optional
        Motor vector of each action of a batch (a table per action).
    pose_motor : callable ``(before, after) -> array of shape (n, d_motor)``, optional
        Motor vectors from the poses before and after each step, for action sets whose effect
        depends on the pose (turn / forward); :func:`pose_change` makes one. Give exactly one of
        ``motor_vectors`` and ``pose_motor``.
    evaluation_starts : callable ``(n, rng) -> array of shape (n_starts, d_pose)``
        Default start poses (``n`` may be None; ``rng`` is a ``numpy.random.Generator``).
    is_success : callable ``(env, observation, reward, terminated, info) -> bool``, optional
        Whether the goal is reached. Without it the success rule is a guess:
        ``info["is_success"]`` where the wrapped env reports it, else ``terminated and
        reward > 0``; the adapter then says so (``guesses_success``) and a report in which
        trajectories terminate but none succeeds carries a warning.
    shortest_path_lengths : callable ``(starts) -> array of int``, optional
        For policy optimality.
    score_discount : float, default=1.0
        The trajectory score's discount.
    start_in_reset : bool, default=False
        The wrapped env's own ``reset`` takes ``options["start"]`` and starts there (a wrapper
        of the recipe's, as :class:`~embedding.recipes.MazeTask`): the adapter passes the option
        on and resets once, instead of a reset and then ``set_start``.

    Raises
    ------
    TypeError
        A required piece (``pose``, ``set_start``, ``evaluation_starts``, one of the motor
        pieces) missing or not callable: one error naming every such piece.

    Examples
    --------
    FrozenLake, whose state is ``row * ncol + col`` (:mod:`embedding.recipes` registers it as
    ``SensorimotorFrozenLake-v1``)::

        import gymnasium as gym
        import numpy as np

        lake = gym.make("FrozenLake-v1", is_slippery=False)
        ncol = lake.unwrapped.ncol

        def set_start(e, pose):
            e.unwrapped.s = int(pose[0]) * ncol + int(pose[1])
            return e.unwrapped.s

        env = SensorimotorAdapter(
            lake,
            pose=lambda e: divmod(int(e.unwrapped.s), ncol),
            set_start=set_start,
            motor_vectors=lambda a: np.array([(0, -1), (1, 0), (0, 1), (-1, 0)])[a],
            evaluation_starts=lambda n, rng: np.array([(0, 0), (0, 1), (1, 0)]),
        )
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        pose: Callable[[Any], npt.ArrayLike] | None = None,
        set_start: Callable[[Any, npt.NDArray[np.float64]], Any] | None = None,
        motor_vectors: Callable[[npt.ArrayLike], npt.ArrayLike] | None = None,
        pose_motor: Callable[[Any, Any], npt.ArrayLike] | None = None,
        evaluation_starts: Callable[[int | None, np.random.Generator], npt.ArrayLike] | None = None,
        is_success: Callable[..., bool] | None = None,
        shortest_path_lengths: Callable[[npt.ArrayLike], npt.ArrayLike] | None = None,
        score_discount: float = 1.0,
        start_in_reset: bool = False,
    ) -> None:
        if not isinstance(env, gym.Env):
            raise TypeError(f"env must be a gymnasium.Env; got {type(env).__name__}.")
        pieces = {"pose": pose, "set_start": set_start, "evaluation_starts": evaluation_starts}
        if start_in_reset:
            del pieces["set_start"]
        optional = {
            "is_success": is_success,
            "shortest_path_lengths": shortest_path_lengths,
            "motor_vectors": motor_vectors,
            "pose_motor": pose_motor,
        }
        bad = [
            f"{k} (got {type(v).__name__})"
            for k, v in {**pieces, **optional}.items()
            if (v is None and k in pieces) or (v is not None and not callable(v))
        ]
        if (motor_vectors is None) == (pose_motor is None):
            both = "both" if motor_vectors is not None else "neither"
            bad.append(f"exactly one of motor_vectors and pose_motor (got {both})")
        if bad:
            raise TypeError(
                "SensorimotorAdapter needs callables for pose, set_start, evaluation_starts and "
                f"one of motor_vectors / pose_motor; missing or not callable: {'; '.join(bad)}."
            )
        super().__init__(env)
        self._pose = pose
        self._set_start = set_start
        self.start_in_reset = bool(start_in_reset)
        self._motor_vectors = motor_vectors
        self._evaluation_starts = evaluation_starts
        self._is_success = is_success
        self.guesses_success = is_success is None
        self.score_discount = float(score_discount)
        self._adapter_spec: Any = None
        if shortest_path_lengths is not None:  # optional part: present only when given
            self.shortest_path_lengths = shortest_path_lengths
        if pose_motor is not None:
            self._pose_motor = pose_motor
            self.motor_from_poses = self._motor_from_poses

    @property
    def unwrapped(self) -> Any:
        """The adapter itself: it is where the sensorimotor protocol lives."""
        return self

    @property
    def spec(self) -> Any:
        """The spec ``gym.make`` gave the adapted env; the wrapped env's when made by hand."""
        return self._adapter_spec if self._adapter_spec is not None else self.env.spec

    @spec.setter
    def spec(self, value: Any) -> None:
        self._adapter_spec = value

    @property
    def _np_random(self) -> Any:
        """The wrapped env's generator (gymnasium's ``check_env`` reads it on ``unwrapped``)."""
        return self.env.unwrapped._np_random

    @_np_random.setter
    def _np_random(self, value: Any) -> None:
        self.env.unwrapped._np_random = value

    @property
    def max_steps(self) -> int | None:
        """The wrapped env's step limit (spec ``max_episode_steps``, else its ``max_steps``)."""
        limit = getattr(self.env.spec, "max_episode_steps", None)
        if limit is None:
            limit = getattr(self.env.unwrapped, "max_steps", None)
        return int(limit) if isinstance(limit, (int, np.integer)) and limit >= 1 else None

    def _info(self, info: dict[str, Any], success: bool) -> dict[str, Any]:
        info = dict(info)
        assert self._pose is not None
        info["pose"] = np.asarray(self._pose(self.env), dtype=np.float64).reshape(-1)
        info["is_success"] = bool(success)
        return info

    def _success(self, obs: Any, reward: Any, terminated: bool, info: dict[str, Any]) -> bool:
        if self._is_success is not None:
            return bool(self._is_success(self.env, obs, reward, terminated, info))
        return bool(info.get("is_success", terminated and float(reward) > 0))

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the wrapped env; with ``options["start"]``, move it there."""
        options = dict(options or {})
        if self.start_in_reset:  # the wrapped env starts where asked itself
            obs, info = self.env.reset(seed=seed, options=options or None)
            success = self._success(obs, 0.0, False, info) if self._is_success else False
            return obs, self._info(info, success)
        start = options.pop("start", None)
        obs, info = self.env.reset(seed=seed, options=options or None)
        if start is not None:
            assert self._set_start is not None
            obs = self._set_start(self.env, np.asarray(start, dtype=np.float64))
        success = self._success(obs, 0.0, False, {}) if self._is_success else False
        return obs, self._info(info, success)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the wrapped env and add ``info["pose"]`` and ``info["is_success"]``."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return (
            obs,
            reward,
            terminated,
            truncated,
            self._info(info, self._success(obs, reward, terminated, info)),
        )

    def motor_vectors(self, actions: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Motor vector of each action, shape (n, d_motor) (adapters given ``motor_vectors``)."""
        if self._motor_vectors is None:
            raise ValueError(
                "this adapter derives motor vectors from pose changes (pose_motor); use "
                "motor_from_poses(before, after), which rollouts call."
            )
        a = np.asarray(actions)
        n = a.shape[0] if a.ndim else 1
        return np.asarray(self._motor_vectors(a), dtype=np.float64).reshape(n, -1)

    def _motor_from_poses(self, before: npt.ArrayLike, after: npt.ArrayLike) -> Any:
        b = np.atleast_2d(np.asarray(before, dtype=np.float64))
        a = np.atleast_2d(np.asarray(after, dtype=np.float64))
        return np.asarray(self._pose_motor(b, a), dtype=np.float64).reshape(b.shape[0], -1)

    def evaluation_starts(
        self, n: int | None = None, rng: np.random.Generator | None = None
    ) -> npt.NDArray[np.float64]:
        """Default start poses, shape (n_starts, d_pose)."""
        rng = self.env.unwrapped.np_random if rng is None else rng
        assert self._evaluation_starts is not None
        return np.atleast_2d(np.asarray(self._evaluation_starts(n, rng), dtype=np.float64))
