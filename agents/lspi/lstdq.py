"""LSTDQ (Lagoudakis & Parr 2003, section 5): the linear system of one policy evaluation.

:func:`prepare` builds, once per batch of samples, the parts of ``A w = b`` that do not depend
on the evaluated policy; :func:`lstdq` solves it for one policy; :func:`next_actions` is the
greedy step on the samples' next states. :class:`smembed.agents.lspi.LSPI` alternates the two.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from smembed.agents.features import BasisFunction
from smembed.agents.lspi.buffers import Samples
from smembed.agents.lspi.policies import greedy_actions, tie_atol

__all__ = ["DENSE_FRACTION", "Design", "lstdq", "merge_rows", "next_actions", "prepare", "solve"]

#: Above this fraction of non-zeros the LSTDQ matrix is solved densely (LAPACK), below it
#: with a sparse LU (SuperLU).
DENSE_FRACTION = 0.05


@dataclass
class Design:
    """What LSTDQ needs from a batch of samples, computed once per batch.

    Identical transitions are merged and weighted by their counts (A and b are sums over
    samples, so this is exact), and each distinct non-terminal next observation appears once.
    """

    base: sp.csr_matrix  # ridge I + Phi^T C Phi, shape (k, k)
    b: npt.NDArray[np.float64]  # Phi^T C r, shape (k,)
    coupling: sp.csr_matrix  # Phi^T C G, shape (k, n_next): G maps merged rows to next states
    next_observations: npt.NDArray[Any]  # distinct non-terminal next observations (n_next, ...)
    next_priority: npt.NDArray[np.float64]  # tie scores there, shape (n_next, n_actions)
    n_distinct: int
    # diag(base) when base is diagonal (features never share a sample, as tabular ones), else None
    diagonal: npt.NDArray[np.float64] | None


def merge_rows(*columns: npt.NDArray[Any]) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Return the first index of each distinct row of the stacked columns, and the inverse."""
    table = np.ascontiguousarray(
        np.column_stack([np.asarray(c).reshape(len(c), -1).astype(np.float64) for c in columns])
    )
    keys = table.view(np.dtype((np.void, table.dtype.itemsize * table.shape[1]))).reshape(-1)
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    return first.astype(np.int64), inverse.reshape(-1).astype(np.int64)


def prepare(
    samples: Samples, basis: BasisFunction, ridge: float, tie_scores: npt.NDArray[np.float64]
) -> Design:
    """Merge identical transitions and build the iteration-independent parts of A and b.

    Parameters
    ----------
    samples : Samples
    basis : BasisFunction
        The features ``phi``.
    ridge : float
        ``A`` starts as ``ridge * I``.
    tie_scores : ndarray of shape (n_features,)
        The policy's tie-breaking weights (:class:`LinearQPolicy`).

    Returns
    -------
    Design
    """
    first, inverse = merge_rows(
        samples.observations,
        samples.actions,
        samples.rewards,
        samples.next_observations,
        samples.terminated,
    )
    counts = np.bincount(inverse, minlength=len(first)).astype(np.float64)
    x, a = samples.observations[first], samples.actions[first]
    r, term = samples.rewards[first], samples.terminated[first]
    phi = basis.features(x, a + basis._action_start)
    weighted = sp.csr_matrix(phi.T.multiply(counts[None, :]))  # Phi^T C, shape (k, m)
    k = basis.n_features
    base = sp.csr_matrix(ridge * sp.identity(k, format="csr") + weighted @ phi)
    b = np.asarray(weighted @ r).reshape(-1)
    live = np.flatnonzero(~term)
    nxt = samples.next_observations[first][live]
    if len(live):
        rep, which = merge_rows(nxt)
        next_obs = nxt[rep]
    else:
        which = np.zeros(0, dtype=np.int64)
        next_obs = nxt
    g = sp.csr_matrix((np.ones(len(live)), (live, which)), shape=(len(first), len(next_obs)))
    coupling = sp.csr_matrix(weighted @ g)
    priority = basis.q_values(next_obs, tie_scores)
    diag = base.diagonal()
    is_diagonal = base.nnz == np.count_nonzero(diag)
    return Design(base, b, coupling, next_obs, priority, len(first), diag if is_diagonal else None)


def next_actions(
    design: Design, basis: BasisFunction, w: npt.NDArray[np.float64], tie_tol: float
) -> npt.NDArray[np.int64]:
    """Greedy action indices of the weights ``w`` at the design's next states, shape (n_next,)."""
    q = basis.q_values(design.next_observations, w)
    return greedy_actions(q, design.next_priority, tie_tol, tie_atol(w))


def lstdq(
    design: Design, basis: BasisFunction, gamma: float, actions: npt.NDArray[np.int64]
) -> npt.NDArray[np.float64]:
    """Weights of the Q-function of the policy that takes ``actions`` at the next states."""
    phi_next = basis.features(design.next_observations, actions + basis._action_start)
    a = sp.csr_matrix(design.base - gamma * (design.coupling @ phi_next))
    if design.diagonal is None:
        return solve(a, design.b)
    # base is diagonal, so a feature j that no phi(s', pi(s')) uses couples to nothing but
    # the used ones J: solve the J block, then each other weight by one division (exact).
    used = np.unique(phi_next.indices)
    w = np.zeros(len(design.b))
    w[used] = solve(sp.csr_matrix(a[used][:, used]), design.b[used])
    rest = np.ones(len(w), dtype=bool)
    rest[used] = False
    diag = design.diagonal[rest]
    rhs = design.b[rest] - a[rest][:, used] @ w[used]
    w[rest] = np.divide(rhs, diag, out=np.zeros_like(rhs), where=diag != 0)
    return w


def solve(a: sp.csr_matrix, b: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Solve ``a x = b``: sparse LU, or LAPACK when ``a`` is dense; least squares if singular."""
    k = a.shape[0]
    if a.nnz > DENSE_FRACTION * k * k:
        dense = a.toarray()
        try:
            out: npt.NDArray[np.float64] = scipy.linalg.solve(dense, b, check_finite=False)
        except (np.linalg.LinAlgError, scipy.linalg.LinAlgError):
            warnings.warn("LSTDQ matrix is singular; using least squares.", stacklevel=4)
            out = np.linalg.lstsq(dense, b, rcond=None)[0]
        return out
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", spla.MatrixRankWarning)
            out = spla.splu(a.tocsc()).solve(b)
    except (RuntimeError, spla.MatrixRankWarning):
        warnings.warn("LSTDQ matrix is singular; using least squares (LSQR).", stacklevel=4)
        out = spla.lsqr(a, b, atol=1e-14, btol=1e-14)[0]
    return out
