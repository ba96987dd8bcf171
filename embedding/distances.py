"""Trajectory distances: the paper's DTW and variants behind one interface.

Every distance maps a list of motor-vector sequences (``list`` of ndarray of shape
``(length_i, d)``, validated by :func:`trajectory_distances`) to a distance matrix of shape
``(n, n)``. Adding a distance is one function and one entry in :data:`DISTANCES`.

Sequences are used as given: the rollout layer decides what a sequence holds. It ends every
sequence with a zero motor vector at the goal, so that the goal state itself has a sequence (the
one-element ``[[0, 0]]``); the DTW distance from any sequence to it is then the sum of the norms
of its motor vectors, i.e. the path's motor length.

Every base distance also comes as ``<name>-cut``: the trajectories that did not reach the goal are
first cut after their first full cycle (:func:`embedding.edit_distances.cut_cycles`), so that a
capped trajectory's repetition does not dominate the matrix. Those distances need to know which
trajectories reached the goal (``reached`` of :func:`trajectory_distances`); nothing else about
the policy enters them. :data:`GRADED` names the graded measure that every report carries beside
the paper's (``docs/measures.md`` says how it was chosen).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.spatial.distance import pdist, squareform

from smembed._checks import OneOf, ParameterError, check
from smembed.embedding.dtw import as_sequences, pairwise_dtw

# The edit distances' numba kernels are imported when one is first used (not with this module), so
# `import smembed.embedding` stays free of numba and the paper's DTW keeps its cold-start path.

__all__ = [
    "DEFAULT_DISTANCE",
    "DISTANCES",
    "GRADED",
    "check_distance",
    "cut_capped",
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


def dtw_penalty_distances(sequences: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
    """DTW charging 1 (one unit move) per repeat (:func:`~embedding.edit_distances.dtw_penalty`)."""
    from smembed.embedding.edit_distances import pairwise_dtw_penalty

    return pairwise_dtw_penalty(sequences, penalty=1.0)


def twed_distances(sequences: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
    """Time-warp edit distance, nu 0.001, lam 1 (:func:`~embedding.edit_distances.twed`)."""
    from smembed.embedding.edit_distances import pairwise_twed

    return pairwise_twed(sequences, nu=0.001, lam=1.0)


def erp_distances(sequences: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
    """Edit distance with real penalty (:func:`~embedding.edit_distances.pairwise_erp`)."""
    from smembed.embedding.edit_distances import pairwise_erp

    return pairwise_erp(sequences)


def cut_capped(fn: DistanceFn) -> Callable[..., npt.NDArray[np.float64]]:
    """``fn`` after cutting the trajectories that did not reach the goal after their first cycle.

    The returned function takes ``(sequences, reached)``; ``reached`` is a bool per sequence.
    A sequence ends with the rollout layer's zero vector, which is kept after the cut.
    """

    def distances(
        sequences: list[npt.NDArray[np.float64]], reached: npt.NDArray[np.bool_]
    ) -> npt.NDArray[np.float64]:
        from smembed.embedding.edit_distances import _cut_lengths

        ok = np.asarray(reached, dtype=bool)
        cut = list(sequences)
        todo = [i for i, s in enumerate(sequences) if not ok[i] and s.shape[0] >= 3]
        if todo:  # cut them all at once (the terminal zero vector stays after the cut)
            kept = _cut_lengths([sequences[i][:-1] for i in todo], 2)
            for i, k in zip(todo, kept.tolist(), strict=True):
                cut[i] = np.vstack([sequences[i][:k], sequences[i][-1:]])
        return fn(cut)

    distances.__name__ = f"{fn.__name__}_cut"
    distances.needs_reached = True  # type: ignore[attr-defined]
    return distances


_BASE: dict[str, DistanceFn] = {
    "dtw": dtw_distances,
    "dtw-remaining": remaining_displacement_dtw_distances,
    "goal-aligned": goal_aligned_distances,
    "dtw-penalty": dtw_penalty_distances,
    "erp": erp_distances,
    "twed": twed_distances,
}

#: Trajectory distances by name; ``"dtw"`` (the paper's) is the default. Each base distance has a
#: ``-cut`` variant (module docstring), which needs ``reached``.
DISTANCES: dict[str, Callable[..., npt.NDArray[np.float64]]] = {
    **_BASE,
    **{f"{name}-cut": cut_capped(fn) for name, fn in _BASE.items()},
}

#: The graded measure reported beside the paper's error (``graded_error``).
GRADED = "erp-cut"
#: The paper's distance, the default of every measurement (:data:`embedding.settings.DEFAULTS`).
DEFAULT_DISTANCE = "dtw"


def check_distance(distance: Any, name: str = "distance") -> str:
    """Return the name of a distance (a callable's ``__name__``), or raise naming ``name``.

    The one check of a trajectory distance: a name in :data:`DISTANCES` or a callable. The
    measurement's settings (:class:`embedding.settings.MeasurementSettings`) and
    :func:`trajectory_distances` call it.

    Raises
    ------
    ParameterError
        ``"distance must be one of 'dtw', ...; got 'x'."`` for an unknown name; a value that is
        neither a string nor a callable is told both choices.
    """
    if callable(distance):
        return str(getattr(distance, "__name__", "callable"))
    if isinstance(distance, str):
        return str(check(name, distance, OneOf(tuple(DISTANCES))))
    raise ParameterError(name, "a name in embedding.distances.DISTANCES or a callable", distance)


def trajectory_distances(
    sequences: Sequence[npt.ArrayLike],
    distance: str | DistanceFn = DEFAULT_DISTANCE,
    reached: npt.ArrayLike | None = None,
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
        ndarray of shape ``(length_i, d)`` and returning an ``(n, n)`` matrix. The ``-cut``
        variants of every name cut the trajectories that did not reach the goal first.
    reached : array-like of bool, shape (n,), optional
        Whether each trajectory reached the goal; required by the ``-cut`` distances (and by a
        callable with an attribute ``needs_reached = True``, which is then called with it).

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
    fn = _distance_function(distance)
    seqs = as_sequences(sequences)
    n = len(seqs)
    if getattr(fn, "needs_reached", False):
        if reached is None:
            raise ValueError(
                f"distance {distance!r} cuts the trajectories that did not reach the goal and "
                "needs reached (one bool per sequence); got None."
            )
        ok = np.asarray(reached, dtype=bool).reshape(-1)
        if ok.shape != (n,):
            raise ValueError(f"reached must hold one bool per sequence ({n}); got {ok.shape}.")
        needs: Any = fn  # a DistanceFn that also takes reached
        out = np.asarray(needs(seqs, ok), dtype=np.float64)
    else:
        out = np.asarray(fn(seqs), dtype=np.float64)
    if out.shape != (n, n):
        raise ValueError(
            f"distance must return a matrix of shape ({n}, {n}) for {n} sequences; "
            f"got shape {out.shape}."
        )
    return out


def _distance_function(distance: str | DistanceFn) -> Callable[..., Any]:
    """Return the function of a name in :data:`DISTANCES`, or the callable itself."""
    check_distance(distance)
    return DISTANCES[distance] if isinstance(distance, str) else distance
