"""Trajectory distances: the paper's DTW and variants behind one interface.

Every distance maps a list of motor-vector sequences (``list`` of ndarray of shape
``(length_i, d)``, validated by :func:`trajectory_distances`) to a distance matrix of shape
``(n, n)``. Adding a distance is one function and one entry in :data:`DISTANCES`.

Sequences are used as given: the rollout layer decides what a sequence holds. It ends every
sequence with a zero motor vector at the goal, so that the goal state itself has a sequence (the
one-element ``[[0, 0]]``); the DTW distance from any sequence to it is then the sum of the norms
of its motor vectors, i.e. the path's motor length.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt
from scipy.spatial.distance import pdist, squareform

from smembed.embedding.dtw import as_sequences, pairwise_dtw

__all__ = [
    "DISTANCES",
    "dtw_distances",
    "goal_aligned_distances",
    "remaining_displacement",
    "remaining_displacement_dtw_distances",
    "trajectory_distances",
]

DistanceFn = Callable[[list[npt.NDArray[np.float64]]], npt.NDArray[np.float64]]


def dtw_distances(sequences: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
    """Compute the paper's distance: DTW between motor-vector sequences (see :func:`dtw`).

    Parameters
    ----------
    sequences : list of ndarray of shape (length_i, d)

    Returns
    -------
    distances : ndarray of shape (n, n)
    """
    return pairwise_dtw(sequences)


def remaining_displacement(sequence: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Per step, the sum of the motor vectors still to go: ``r[t] = sum(sequence[t:])``.

    Parameters
    ----------
    sequence : ndarray of shape (length, d)

    Returns
    -------
    ndarray of shape (length, d)
        The reverse cumulative sum; ``r[0]`` is the whole displacement, ``r[-1]`` the last vector
        (zero when the sequence ends with the goal's zero motor vector).
    """
    return np.cumsum(sequence[::-1], axis=0)[::-1]


def remaining_displacement_dtw_distances(
    sequences: list[npt.NDArray[np.float64]],
) -> npt.NDArray[np.float64]:
    """DTW between the remaining-displacement sequences (:func:`remaining_displacement`).

    Parameters
    ----------
    sequences : list of ndarray of shape (length_i, d)

    Returns
    -------
    distances : ndarray of shape (n, n)
    """
    return pairwise_dtw([remaining_displacement(s) for s in sequences])


def goal_aligned_distances(sequences: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
    """Per-step distance with both sequences aligned at their end (the goal).

    The shorter sequence is padded at its start with zero vectors to the other's length, and the
    Euclidean distances between the vectors of each step are summed:
    ``d(a, b) = sum_t ||a'[t] - b'[t]||`` over the padded ``a'``, ``b'``.

    Parameters
    ----------
    sequences : list of ndarray of shape (length_i, d)

    Returns
    -------
    distances : ndarray of shape (n, n)
    """
    n, d = len(sequences), sequences[0].shape[1]
    length = max(s.shape[0] for s in sequences)
    padded = np.zeros((length, n, d))
    for i, s in enumerate(sequences):
        padded[length - s.shape[0] :, i] = s
    condensed = np.zeros(n * (n - 1) // 2)
    for step in padded:
        condensed += pdist(step)
    return squareform(condensed)


#: Trajectory distances by name; ``"dtw"`` (the paper's) is the default.
DISTANCES: dict[str, DistanceFn] = {
    "dtw": dtw_distances,
    "dtw-remaining": remaining_displacement_dtw_distances,
    "goal-aligned": goal_aligned_distances,
}


def trajectory_distances(
    sequences: Sequence[npt.ArrayLike], distance: str | DistanceFn = "dtw"
) -> npt.NDArray[np.float64]:
    """Distance matrix between motor-vector sequences.

    Parameters
    ----------
    sequences : sequence of array-like, each of shape (length_i, d) or (length_i,)
        At least one sequence; each with at least one step, all with the same ``d``, finite.
    distance : str or callable, default="dtw"
        A name in :data:`DISTANCES` (``"dtw"``: the paper's DTW over motor vectors;
        ``"dtw-remaining"``: DTW over remaining-displacement sequences; ``"goal-aligned"``:
        per-step distance aligned at the goal), or a function taking the validated ``list`` of
        ndarray of shape ``(length_i, d)`` and returning an ``(n, n)`` matrix.

    Returns
    -------
    distances : ndarray of shape (n, n)

    Raises
    ------
    ValueError
        On invalid sequences (see :func:`~embedding.dtw.as_sequences`), an unknown distance name
        or a callable whose result is not of shape ``(n, n)``.
    TypeError
        If ``distance`` is neither a string nor a callable.
    """
    if isinstance(distance, str):
        if distance not in DISTANCES:
            raise ValueError(
                f"distance must be one of {sorted(DISTANCES)} or a callable; got {distance!r}."
            )
        fn = DISTANCES[distance]
    elif callable(distance):
        fn = distance
    else:
        raise TypeError(
            f"distance must be a name in {sorted(DISTANCES)} or a callable; "
            f"got {type(distance).__name__}."
        )
    seqs = as_sequences(sequences)
    out = np.asarray(fn(seqs), dtype=np.float64)
    n = len(seqs)
    if out.shape != (n, n):
        raise ValueError(
            f"distance must return a matrix of shape ({n}, {n}) for {n} sequences; "
            f"got shape {out.shape}."
        )
    return out
