"""Wrappers for the sensorimotor environments."""

from __future__ import annotations

import copy
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from smembed._checks import Real, check


class PoseObservation(gym.Wrapper[npt.NDArray[np.float64], Any, Any, Any]):
    """Replace the observation with the ground-truth pose (for oracle policies only).

    The observation becomes ``info["pose"]`` (a copy), so that a policy that is allowed to cheat,
    such as :class:`agents.HandCodedOraclePolicy`, goes through the same batched ``predict`` path
    as every other policy. Embeddings of such a policy measure what an oracle knows, not what can
    be learned from perception.

    Parameters
    ----------
    env : gymnasium.Env
        An environment whose ``reset`` and ``step`` put the pose in ``info["pose"]`` (a copy of
        it is reset once to read the pose's shape).
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        _, info = copy.deepcopy(env).reset()  # a copy: wrapping does not reset the env
        if "pose" not in info:
            raise ValueError(
                f"env must report info['pose'] on reset and step; {env.unwrapped!r} does not."
            )
        d = np.asarray(info["pose"]).shape
        self.observation_space = spaces.Box(-np.inf, np.inf, d, np.float64)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float64], dict[str, Any]]:
        """Reset the wrapped env; the observation is the start pose."""
        _, info = self.env.reset(seed=seed, options=options)
        return np.array(info["pose"], dtype=np.float64), info

    def step(
        self, action: Any
    ) -> tuple[npt.NDArray[np.float64], SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the wrapped env; the observation is the new pose."""
        _, reward, terminated, truncated, info = self.env.step(action)
        return np.array(info["pose"], dtype=np.float64), reward, terminated, truncated, info


class StepCost(gym.wrappers.TransformReward[Any, Any]):
    """Subtract a constant ``cost`` from every reward: a sparse 0/1 goal reward becomes -1/0.

    gymnasium's :class:`~gymnasium.wrappers.TransformReward` with the function fixed, so that a
    hyperparameter file in the zoo's format can name it (``env_wrapper:`` takes a class and its
    keyword arguments, not a lambda). With gymnasium-robotics' PointMaze (reward 1 at the goal,
    0 elsewhere) and ``cost=1`` it gives the -1/0 convention of gymnasium-robotics' own Fetch tasks:
    every step away from the goal costs 1, so a value function that starts near 0 is optimistic
    about the unvisited states and an off-policy learner explores towards them. The measurement
    never reads rewards (success is the env's own flag), so the wrapper changes training only.

    Parameters
    ----------
    env : gymnasium.Env
    cost : float, default=1.0
        Subtracted from each reward; finite.
    """

    def __init__(self, env: gym.Env[Any, Any], cost: float = 1.0) -> None:
        self.cost = float(check("cost", cost, Real()))
        super().__init__(env, lambda r: float(r) - self.cost)
