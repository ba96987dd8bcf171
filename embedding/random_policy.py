"""The random walk: uniformly random actions through SB3's batched ``predict``.

The floor of every comparison (the random-walk baseline of :mod:`embedding.baselines`, the
suite's random learner); in ``embedding`` because the baselines need it and ``embedding`` may
not import ``agents``.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["RandomPolicy"]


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
