"""Give a foreign gymnasium environment the sensorimotor protocol, so it can be measured."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt

__all__ = ["SensorimotorAdapter"]


class SensorimotorAdapter(gym.Wrapper[Any, Any, Any, Any]):
    """Wrap an environment that lacks the sensorimotor protocol (:mod:`embedding.protocol`).

    The adapter is what ``env.unwrapped`` returns for everything stacked on top of it (its own
    ``unwrapped`` is itself), so :func:`embedding.evaluate` finds the protocol there; the wrapped
    environment stays reachable as ``adapter.env``.

    Parameters
    ----------
    env : gymnasium.Env
        The foreign environment.
    pose : callable ``(env) -> array-like of shape (d_pose,)``
        Ground-truth pose of the wrapped env's current state (for measuring only).
    set_start : callable ``(env, pose) -> observation``
        Put the wrapped env (just reset) at ``pose`` and return the observation there.
    motor_vectors : callable ``(actions) -> array of shape (n, d_motor)``
        Motor vector of each action of a batch.
    evaluation_starts : callable ``(n, rng) -> array of shape (n_starts, d_pose)``
        Default start poses (``n`` may be None; ``rng`` is a ``numpy.random.Generator``).
    is_success : callable ``(env, observation, reward, terminated, info) -> bool``, optional
        Whether the goal is reached; default ``info.get("is_success", terminated and
        reward > 0)``.
    shortest_path_lengths : callable ``(starts) -> array of int``, optional
        For policy optimality.
    score_discount : float, default=1.0
        The trajectory score's discount.

    Examples
    --------
    FrozenLake, whose state is ``row * ncol + col``::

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
        pose: Callable[[Any], npt.ArrayLike],
        set_start: Callable[[Any, npt.NDArray[np.float64]], Any],
        motor_vectors: Callable[[npt.ArrayLike], npt.ArrayLike],
        evaluation_starts: Callable[[int | None, np.random.Generator], npt.ArrayLike],
        is_success: Callable[..., bool] | None = None,
        shortest_path_lengths: Callable[[npt.ArrayLike], npt.ArrayLike] | None = None,
        score_discount: float = 1.0,
    ) -> None:
        super().__init__(env)
        for name, fn in (
            ("pose", pose),
            ("set_start", set_start),
            ("motor_vectors", motor_vectors),
            ("evaluation_starts", evaluation_starts),
        ):
            if not callable(fn):
                raise TypeError(f"{name} must be callable; got {type(fn).__name__}.")
        self._pose = pose
        self._set_start = set_start
        self._motor_vectors = motor_vectors
        self._evaluation_starts = evaluation_starts
        self._is_success = is_success
        self.score_discount = float(score_discount)
        if shortest_path_lengths is not None:  # optional part: present only when given
            self.shortest_path_lengths = shortest_path_lengths

    @property
    def unwrapped(self) -> Any:
        """The adapter itself: it is where the sensorimotor protocol lives."""
        return self

    def _info(self, info: dict[str, Any], success: bool) -> dict[str, Any]:
        info = dict(info)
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
        start = options.pop("start", None)
        obs, info = self.env.reset(seed=seed, options=options or None)
        if start is not None:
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
        """Motor vector of each action, shape (n, d_motor)."""
        a = np.asarray(actions)
        n = a.shape[0] if a.ndim else 1
        return np.asarray(self._motor_vectors(a), dtype=np.float64).reshape(n, -1)

    def evaluation_starts(
        self, n: int | None = None, rng: np.random.Generator | None = None
    ) -> npt.NDArray[np.float64]:
        """Default start poses, shape (n_starts, d_pose)."""
        rng = self.env.unwrapped.np_random if rng is None else rng
        return np.atleast_2d(np.asarray(self._evaluation_starts(n, rng), dtype=np.float64))
