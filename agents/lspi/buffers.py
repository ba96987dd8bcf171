"""LSPI's samples: a batch of encoded transitions, and the buffer that collects it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["ENCODE_CHUNK", "SampleBuffer", "Samples"]

#: Observations buffered before :meth:`BasisFunction.encode` compacts them (bounds the memory
#: of large observations such as GridWorld's one-hot variant).
ENCODE_CHUNK = 4096


@dataclass
class Samples:
    """A batch of transitions, with observations as the basis encodes them.

    Attributes
    ----------
    observations : ndarray of shape (n, ...)
        ``basis.encode`` of the observations before each action.
    actions : ndarray of int, shape (n,)
        Action indices ``0..n_actions - 1``.
    rewards : ndarray of float, shape (n,)
    next_observations : ndarray of shape (n, ...)
        ``basis.encode`` of the observations after each action.
    terminated : ndarray of bool, shape (n,)
        True where the episode terminated (not where it was truncated): LSTDQ takes
        ``phi(s', a') = 0`` there.
    """

    observations: npt.NDArray[Any]
    actions: npt.NDArray[np.int64]
    rewards: npt.NDArray[np.float64]
    next_observations: npt.NDArray[Any]
    terminated: npt.NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.actions)


class SampleBuffer:
    """Transitions as they are collected; observations encoded every :data:`ENCODE_CHUNK`."""

    def __init__(self, n: int, encode: Callable[[npt.NDArray[Any]], npt.NDArray[Any]]):
        self.encode = encode
        self.actions = np.empty(n, dtype=np.int64)
        self.rewards = np.empty(n, dtype=np.float64)
        self.terminated = np.empty(n, dtype=bool)
        self.raw: tuple[list[Any], list[Any]] = ([], [])
        self.encoded: tuple[list[npt.NDArray[Any]], list[npt.NDArray[Any]]] = ([], [])

    def add(self, i: int, obs: Any, action: int, reward: Any, next_obs: Any, term: Any) -> None:
        """Store transition ``i``."""
        self.raw[0].append(obs)
        self.raw[1].append(next_obs)
        self.actions[i] = action
        self.rewards[i] = float(reward)
        self.terminated[i] = bool(term)
        if len(self.raw[0]) == ENCODE_CHUNK:
            self._flush()

    def _flush(self) -> None:
        for raw, encoded in zip(self.raw, self.encoded, strict=True):
            if raw:
                encoded.append(self.encode(np.asarray(raw)))
                raw.clear()

    def samples(self) -> Samples:
        """Return the batch (after the last :meth:`add`)."""
        self._flush()
        return Samples(
            observations=np.concatenate(self.encoded[0]),
            actions=self.actions,
            rewards=self.rewards,
            next_observations=np.concatenate(self.encoded[1]),
            terminated=self.terminated,
        )
