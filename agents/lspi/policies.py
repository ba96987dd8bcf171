"""LSPI's policy: the greedy policy of a linear Q-function, with seeded tie-breaking.

Kept apart from the algorithm (:mod:`smembed.agents.lspi.lspi`) as Stable-Baselines3 keeps
``dqn/policies.py`` apart from ``dqn/dqn.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.utils import is_vectorized_observation

from smembed.agents.features import BasisFunction

__all__ = ["LinearQPolicy", "greedy_actions", "tie_atol"]


def greedy_actions(
    q: npt.NDArray[np.float64],
    priority: npt.NDArray[np.float64],
    tie_tol: float,
    atol: float = 0.0,
) -> npt.NDArray[np.int64]:
    """Greedy action indices with deterministic tie-breaking.

    Actions whose value is within ``tie_tol * |max| + atol`` of a row's maximum are tied; among
    them the one with the highest ``priority`` wins.

    Parameters
    ----------
    q : ndarray of shape (n, n_actions)
        Action values.
    priority : ndarray of shape (n, n_actions)
        Tie-breaking scores.
    tie_tol : float
        Relative tolerance.
    atol : float, default=0.0
        Absolute tolerance.

    Returns
    -------
    ndarray of int, shape (n,)
    """
    best = q.max(axis=1, keepdims=True)
    tied = q >= best - (tie_tol * np.abs(best) + atol)
    out: npt.NDArray[np.int64] = np.where(tied, priority, -np.inf).argmax(axis=1)
    return out


def tie_atol(weights: npt.NDArray[np.float64]) -> float:
    """Absolute tie tolerance for :func:`greedy_actions`: ``1e-12 * max |w|`` (0 without weights).

    Near a value of 0 the relative ``tie_tol`` vanishes; this keeps rounding noise there tied.
    """
    return 1e-12 * float(np.abs(weights).max()) if weights.size else 0.0


class LinearQPolicy(BasePolicy):
    """Greedy policy of a linear Q-function ``Q(s, a) = phi(s, a) . w``.

    The weights ``w`` and the tie-breaking scores ``u`` are buffers of this module, so SB3's
    ``save``/``load`` store them in the zip file's ``policy.pth``.

    Tie-breaking: actions within ``tie_tol * |max Q|`` of the best are tied, and the tied action
    with the largest ``phi(s, a) . u`` is taken, where ``u`` is a fixed standard-normal vector
    drawn from the algorithm's seed. With tabular features this is a uniformly random choice
    among the (near-)best actions, drawn once per state: deterministic, reproducible from the
    seed, and biased toward no direction. Breaking ties by the lowest action index instead
    would make every GridWorld path "all norths, then all wests", sequences that DTW cannot
    tell apart. Without a tolerance, equally good actions are ranked by estimation artefacts
    (the ridge term shrinks each value by ``n / (n + ridge)`` per step, ``n`` the sample count)
    and by rounding, not by a draw the seed controls.

    Parameters
    ----------
    observation_space : gymnasium.spaces.Space
    action_space : gymnasium.spaces.Discrete
    basis : BasisFunction
        The features ``phi``.
    tie_tol : float, default=1e-3
        Relative tolerance under which action values count as tied.
    **kwargs
        Passed to :class:`stable_baselines3.common.policies.BasePolicy`.
    """

    weights: th.Tensor
    tie_scores: th.Tensor

    def __init__(
        self,
        observation_space: spaces.Space[Any],
        action_space: spaces.Space[Any],
        basis: BasisFunction,
        tie_tol: float = 1e-3,
        **kwargs: Any,
    ) -> None:
        super().__init__(observation_space, action_space, **kwargs)
        self.basis = basis
        self.tie_tol = float(tie_tol)
        self.register_buffer("weights", th.zeros(basis.n_features, dtype=th.float64))
        self.register_buffer("tie_scores", th.zeros(basis.n_features, dtype=th.float64))

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(basis=self.basis, tie_tol=self.tie_tol)
        return data

    @property
    def w(self) -> npt.NDArray[np.float64]:
        """The weights as a numpy array of shape (n_features,) (a copy when not on the CPU)."""
        out: npt.NDArray[np.float64] = self.weights.detach().cpu().numpy()
        return out

    def set_weights(self, weights: npt.ArrayLike) -> None:
        """Replace the weights; ``weights`` has shape (n_features,)."""
        w = th.as_tensor(np.asarray(weights, dtype=np.float64), device=self.weights.device)
        if w.shape != self.weights.shape:
            raise ValueError(
                f"weights must have shape {tuple(self.weights.shape)}; got {tuple(w.shape)}."
            )
        self.weights.copy_(w)

    def greedy(
        self, encoded: npt.NDArray[Any], weights: npt.NDArray[np.float64] | None = None
    ) -> npt.NDArray[np.int64]:
        """Greedy action indices (``0..n - 1``) of encoded observations, shape (n,)."""
        w = self.w if weights is None else weights
        q = self.basis.q_values(encoded, w)
        priority = self.basis.q_values(encoded, self.tie_scores.detach().cpu().numpy())
        atol = tie_atol(w)
        return greedy_actions(q, priority, self.tie_tol, atol)

    def _encode_batch(self, observation: Any) -> tuple[npt.NDArray[Any], bool]:
        if isinstance(observation, dict):
            raise TypeError("LinearQPolicy takes array observations, not dicts.")
        obs = np.asarray(observation)
        vectorized = is_vectorized_observation(obs, self.observation_space)
        return self.basis.encode(obs if vectorized else obs[None]), vectorized

    def q_values(self, observation: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Return the action values of a batch of observations, shape (n, n_actions)."""
        encoded, _ = self._encode_batch(observation)
        return self.basis.q_values(encoded, self.w)

    def predict(
        self,
        observation: Any,
        state: tuple[npt.NDArray[Any], ...] | None = None,
        episode_start: npt.NDArray[Any] | None = None,
        deterministic: bool = False,
    ) -> tuple[npt.NDArray[Any], tuple[npt.NDArray[Any], ...] | None]:
        """Greedy actions for an observation or a batch (SB3's signature).

        The policy is greedy either way: ``deterministic`` is accepted for compatibility.
        Returns actions of shape (n,) for a batch, a 0-d array for a single observation.
        """
        encoded, vectorized = self._encode_batch(observation)
        actions = self.greedy(encoded) + self.basis._action_start
        return (actions if vectorized else actions[0]), state

    def _predict(self, observation: Any, deterministic: bool = False) -> th.Tensor:
        obs = observation.cpu().numpy() if isinstance(observation, th.Tensor) else observation
        actions = self.greedy(self.basis.encode(obs)) + self.basis._action_start
        return th.as_tensor(actions, device=self.weights.device)

    def forward(self, observation: Any, deterministic: bool = True) -> th.Tensor:
        """Greedy actions of a batch of observations as a tensor."""
        return self._predict(observation, deterministic)
