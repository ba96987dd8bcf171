"""Basis functions for linear Q-functions: ``Q(s, a) = phi(s, a) . w``.

A basis function maps a batch of observations and actions to a sparse feature matrix. It works
in two steps, so that LSPI can store hundreds of thousands of samples compactly:
:meth:`BasisFunction.encode` turns raw observations into compact rows (a state index for
:class:`TabularFeatures`, the float vector itself for :class:`RBFFeatures`), and
:meth:`BasisFunction.features` maps encoded rows and actions to ``phi``.

Two families are provided:

- :class:`TabularFeatures`: one indicator per (state, action) pair, optionally plus a constant
  feature, for ``Discrete`` observations and the one-hot ``Box`` variant of GridWorld.
- :class:`RBFFeatures`: Gaussian radial basis functions on a low-dimensional ``Box``
  observation, one block per action (as Lagoudakis & Parr's pendulum basis).

Write your own by subclassing :class:`BasisFunction` and implementing ``n_features`` and
:meth:`~BasisFunction.features` (and, for speed, :meth:`~BasisFunction.q_values`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp
from gymnasium import spaces

from smembed._checks import Bool, check

__all__ = ["BasisFunction", "RBFFeatures", "TabularFeatures", "make_features"]


class BasisFunction(ABC):
    """State-action features ``phi(s, a)`` of a linear Q-function.

    Parameters
    ----------
    observation_space : gymnasium.spaces.Space
        The environment's observation space; subclasses say which they accept and raise
        ``TypeError`` for others.
    action_space : gymnasium.spaces.Discrete
        The environment's action space.

    Attributes
    ----------
    n_actions : int
        Number of actions.
    n_features : int
        Length of ``phi(s, a)``.
    """

    n_features: int

    def __init__(self, observation_space: spaces.Space[Any], action_space: spaces.Space[Any]):
        if not isinstance(action_space, spaces.Discrete):
            raise TypeError(
                f"{type(self).__name__} needs a Discrete action space; got {action_space}."
            )
        self.observation_space = observation_space
        self.action_space = action_space
        self.n_actions = int(action_space.n)
        self._action_start = int(action_space.start)

    def encode(self, observations: npt.ArrayLike) -> npt.NDArray[Any]:
        """Compact rows for a batch of observations (the default keeps them as float64).

        Parameters
        ----------
        observations : array-like of shape (n, *observation_shape)

        Returns
        -------
        ndarray of shape (n, ...)
            What :meth:`features` and :meth:`q_values` take.
        """
        return np.asarray(observations, dtype=np.float64)

    def action_indices(self, actions: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Actions as indices ``0..n_actions - 1`` (``Discrete(n, start)`` subtracts ``start``)."""
        a = np.asarray(actions).reshape(-1).astype(np.int64) - self._action_start
        if a.size and (a.min() < 0 or a.max() >= self.n_actions):
            raise ValueError(
                f"actions must lie in {self.action_space}; got values "
                f"{a.min() + self._action_start}..{a.max() + self._action_start}."
            )
        return a

    @abstractmethod
    def features(self, encoded: npt.NDArray[Any], actions: npt.ArrayLike) -> sp.csr_matrix:
        """Feature matrix of (observation, action) pairs.

        Parameters
        ----------
        encoded : ndarray of shape (n, ...)
            Observations as returned by :meth:`encode`.
        actions : array-like of int, shape (n,)

        Returns
        -------
        scipy.sparse.csr_matrix of shape (n, n_features)
        """

    def q_values(
        self, encoded: npt.NDArray[Any], weights: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        """``phi(s, a) . weights`` for every action of each encoded observation.

        Parameters
        ----------
        encoded : ndarray of shape (n, ...)
        weights : ndarray of shape (n_features,)

        Returns
        -------
        ndarray of shape (n, n_actions)
        """
        n = len(encoded)
        q = np.empty((n, self.n_actions))
        for a in range(self.n_actions):
            q[:, a] = self.features(encoded, np.full(n, a + self._action_start)) @ weights
        return q

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(observation_space={self.observation_space}, "
            f"action_space={self.action_space}, n_features={self.n_features})"
        )


class TabularFeatures(BasisFunction):
    """One indicator per (state, action) pair, optionally plus a constant feature.

    ``phi(s, a)`` has a 1 at index ``s * n_actions + a`` (and at the last index when
    ``bias=True``), zeros elsewhere: a tabular Q-function. This is the basis of the paper
    author's public LSPI code for GridWorld, which appends the constant feature.

    Parameters
    ----------
    observation_space : gymnasium.spaces.Discrete or gymnasium.spaces.Box
        ``Discrete(n, start)``, or a one-hot ``Box(0, 1, (n,))`` (GridWorld's
        ``obs_type="onehot"``; :meth:`encode` takes the position of the 1 and raises
        ``ValueError`` for rows that are not one-hot).
    action_space : gymnasium.spaces.Discrete
    bias : bool, default=False
        Append a constant feature. It adds nothing a tabular basis cannot already represent,
        and together with LSPI's ridge term it gives every (state, action) pair that no sample
        visits the bias weight as its Q-value: on an 80x80 GridWorld with 200k uniform samples
        that value beats the true values of far cells (about ``0.9 ** 77``) and leaves
        many of them with a wrong greedy action. Hence off by default.

    Examples
    --------
    >>> from gymnasium import spaces
    >>> phi = TabularFeatures(spaces.Discrete(3), spaces.Discrete(2))
    >>> phi.features(phi.encode([2]), [1]).toarray()
    array([[0., 0., 0., 0., 0., 1.]])
    """

    def __init__(
        self,
        observation_space: spaces.Space[Any],
        action_space: spaces.Space[Any],
        bias: bool = False,
    ) -> None:
        super().__init__(observation_space, action_space)
        if isinstance(observation_space, spaces.Discrete):
            self.n_states = int(observation_space.n)
            self._onehot = False
            self._obs_start = int(observation_space.start)
        elif (
            isinstance(observation_space, spaces.Box)
            and len(observation_space.shape) == 1
            and np.all(observation_space.low == 0)
            and np.all(observation_space.high == 1)
        ):
            self.n_states = int(observation_space.shape[0])
            self._onehot = True
            self._obs_start = 0
        else:
            raise TypeError(
                "TabularFeatures needs a Discrete observation space or a one-hot "
                f"Box(0, 1, (n,)); got {observation_space}."
            )
        self.bias = check("bias", bias, Bool())
        self.n_features = self.n_states * self.n_actions + int(self.bias)

    def encode(self, observations: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """State indices ``0..n_states - 1`` of a batch of observations, shape (n,)."""
        obs = np.asarray(observations)
        if self._onehot:
            obs = obs.reshape(-1, self.n_states)
            s = obs.argmax(axis=1)
            if len(obs) and not (
                np.all(obs[np.arange(len(obs)), s] == 1) and np.all(obs.sum(axis=1) == 1)
            ):
                raise ValueError(
                    "observations must be one-hot rows (a single 1, zeros elsewhere) for "
                    "TabularFeatures on a Box space."
                )
            return s.astype(np.int64)
        s = obs.reshape(-1).astype(np.int64) - self._obs_start
        if s.size and (s.min() < 0 or s.max() >= self.n_states):
            raise ValueError(
                f"observations must lie in {self.observation_space}; got values "
                f"{s.min() + self._obs_start}..{s.max() + self._obs_start}."
            )
        return s

    def features(self, encoded: npt.NDArray[Any], actions: npt.ArrayLike) -> sp.csr_matrix:
        """Compute indicator rows, shape (n, n_features); see :meth:`BasisFunction.features`."""
        s = np.asarray(encoded, dtype=np.int64).reshape(-1)
        a = self.action_indices(actions)
        n = len(s)
        if len(a) != n:
            raise ValueError(f"encoded and actions must have one row each; got {n} and {len(a)}.")
        cols = s * self.n_actions + a
        width = 1 + int(self.bias)
        if self.bias:
            cols = np.stack([cols, np.full(n, self.n_features - 1)], axis=1).reshape(-1)
        indptr = np.arange(0, width * n + 1, width, dtype=np.int64)
        return sp.csr_matrix((np.ones(width * n), cols, indptr), shape=(n, self.n_features))

    def q_values(
        self, encoded: npt.NDArray[Any], weights: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        """Rows of the weight table, shape (n, n_actions); see :meth:`BasisFunction.q_values`."""
        s = np.asarray(encoded, dtype=np.int64).reshape(-1)
        table = weights[: self.n_states * self.n_actions].reshape(self.n_states, self.n_actions)
        q = table[s]
        if self.bias:
            q = q + weights[-1]
        return q


class RBFFeatures(BasisFunction):
    """Gaussian radial basis functions on a low-dimensional ``Box`` observation.

    ``phi(s, a)`` has one block of ``n_rbf + bias`` entries per action; the block of action
    ``a`` holds ``exp(-||(s - c_j) / width||^2 / 2)`` for each centre ``c_j`` (and a constant 1
    when ``bias=True``), the other blocks are zero. This is the basis Lagoudakis & Parr (2003)
    use for the inverted pendulum.

    Parameters
    ----------
    observation_space : gymnasium.spaces.Box
        A 1-D ``Box`` of shape ``(d,)``; for anything else (images, a state index) make a
        low-dimensional observation first (a wrapper) or choose another basis.
    action_space : gymnasium.spaces.Discrete
    centers : array-like of shape (n_rbf, d), optional
        The centres. By default a regular grid of ``n_centers`` points per dimension spanning
        ``[low, high]``.
    n_centers : int or sequence of int, default=5
        Grid points per dimension when ``centers`` is not given (at most 10,000 centres).
    width : float or array-like of shape (d,), optional
        Standard deviation of each Gaussian per dimension; by default the grid spacing (or, with
        explicit ``centers``, ``(high - low) / n_rbf ** (1 / d)``).
    low, high : float or array-like of shape (d,), optional
        Bounds of the grid; default the space's bounds, which must then be finite.
    bias : bool, default=True
        Append a constant feature to each action's block.
    """

    def __init__(
        self,
        observation_space: spaces.Space[Any],
        action_space: spaces.Space[Any],
        centers: npt.ArrayLike | None = None,
        n_centers: int | Sequence[int] = 5,
        width: float | npt.ArrayLike | None = None,
        low: float | npt.ArrayLike | None = None,
        high: float | npt.ArrayLike | None = None,
        bias: bool = True,
    ) -> None:
        super().__init__(observation_space, action_space)
        if not (isinstance(observation_space, spaces.Box) and len(observation_space.shape) == 1):
            raise TypeError(
                f"RBFFeatures needs a 1-D Box observation space of shape (d,); got "
                f"{observation_space}."
            )
        d = int(observation_space.shape[0])
        self.dim = d
        lo = np.broadcast_to(
            np.asarray(observation_space.low if low is None else low, dtype=np.float64), (d,)
        )
        hi = np.broadcast_to(
            np.asarray(observation_space.high if high is None else high, dtype=np.float64), (d,)
        )
        if centers is None or width is None:
            if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
                raise ValueError(
                    "low and high must be finite with high > low to place the RBF grid (the "
                    f"space is {observation_space}); pass low= and high=, or centers= and width=."
                )
        spacing: Any  # None when width is given
        if centers is None:
            c, spacing = _grid_centers(n_centers, lo, hi)
        else:
            c = np.asarray(centers, dtype=np.float64)
            if c.ndim != 2 or c.shape[1] != d or len(c) == 0 or not np.all(np.isfinite(c)):
                raise ValueError(
                    f"centers must be a finite array of shape (n_rbf, {d}); got shape "
                    f"{np.shape(centers)}."
                )
            spacing = (hi - lo) / len(c) ** (1 / d) if width is None else None
        wd = spacing if width is None else np.asarray(width, dtype=np.float64)
        wd = np.broadcast_to(wd, (d,)).astype(np.float64)
        if not (np.all(np.isfinite(wd)) and np.all(wd > 0)):
            raise ValueError(f"width must be positive and finite; got {width!r}.")
        check("bias", bias, Bool())
        self.centers: npt.NDArray[np.float64] = c
        self.width: npt.NDArray[np.float64] = wd
        self.bias = bool(bias)
        self.n_rbf = len(c)
        self.block = self.n_rbf + int(self.bias)
        self.n_features = self.block * self.n_actions

    def encode(self, observations: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Observations as float64 rows, shape (n, d)."""
        return np.asarray(observations, dtype=np.float64).reshape(-1, self.dim)

    def state_features(self, encoded: npt.NDArray[Any]) -> npt.NDArray[np.float64]:
        """Compute the per-action block: RBF activations (and the constant), shape (n, block)."""
        z = (np.asarray(encoded, dtype=np.float64)[:, None, :] - self.centers) / self.width
        out = np.exp(-0.5 * np.einsum("nkd,nkd->nk", z, z))
        if self.bias:
            out = np.concatenate([out, np.ones((len(out), 1))], axis=1)
        return out

    def features(self, encoded: npt.NDArray[Any], actions: npt.ArrayLike) -> sp.csr_matrix:
        """One filled block per row, shape (n, n_features); see :meth:`BasisFunction.features`."""
        block = self.state_features(encoded)
        a = self.action_indices(actions)
        n, m = block.shape
        if len(a) != n:
            raise ValueError(f"encoded and actions must have one row each; got {n} and {len(a)}.")
        cols = (a[:, None] * m + np.arange(m)).reshape(-1)
        indptr = np.arange(0, n * m + 1, m, dtype=np.int64)
        return sp.csr_matrix((block.reshape(-1), cols, indptr), shape=(n, self.n_features))

    def q_values(
        self, encoded: npt.NDArray[Any], weights: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        """Block products, shape (n, n_actions); see :meth:`BasisFunction.q_values`."""
        q: npt.NDArray[np.float64] = (
            self.state_features(encoded) @ weights.reshape(self.n_actions, self.block).T
        )
        return q


#: Names accepted by ``LSPI(features=...)`` and :func:`make_features`.
FEATURES: dict[str, type[BasisFunction]] = {"tabular": TabularFeatures, "rbf": RBFFeatures}


def make_features(
    name: str,
    observation_space: spaces.Space[Any],
    action_space: spaces.Space[Any],
    **kwargs: Any,
) -> BasisFunction:
    """Build a basis function by name (``"tabular"`` or ``"rbf"``) for the given spaces."""
    if name not in FEATURES:
        raise ValueError(
            f"features must be one of {sorted(FEATURES)} or a BasisFunction; got {name!r}."
        )
    return FEATURES[name](observation_space, action_space, **kwargs)


def _grid_centers(
    n_centers: int | Sequence[int], lo: npt.NDArray[np.float64], hi: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """RBF centres on a regular grid over ``[lo, hi]`` (``n_centers`` per axis), and its spacing."""
    d = len(lo)
    counts = np.broadcast_to(np.asarray(n_centers), (d,))
    if not np.issubdtype(counts.dtype, np.integer) or np.any(counts < 1):
        raise ValueError(f"n_centers must be positive ints; got {n_centers!r}.")
    if np.prod(counts.astype(np.float64)) > 10_000:
        raise ValueError(
            f"n_centers gives {int(np.prod(counts.astype(np.float64)))} centres in {d} "
            "dimensions (more than 10,000); pass fewer, or centers= explicitly."
        )
    axes = [np.linspace(lo[i], hi[i], int(counts[i])) for i in range(d)]
    c = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d)
    return c, (hi - lo) / np.maximum(counts - 1, 1)
