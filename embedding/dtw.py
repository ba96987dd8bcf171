"""Dynamic time warping between motor-vector sequences, one pair or all pairs.

Definition (the paper's, and dtaidistance's ``inner_dist="euclidean"``)
-----------------------------------------------------------------------
For sequences ``a`` of shape ``(n, d)`` and ``b`` of shape ``(m, d)``::

    c(i, j) = ||a[i] - b[j]||_2                       (Euclidean, not squared)
    D(0, 0) = 0,  D(i, 0) = D(0, j) = inf  for i, j > 0
    D(i, j) = c(i-1, j-1) + min(D(i-1, j-1), D(i-1, j), D(i, j-1))
    dtw(a, b) = D(n, m)

Steps (1, 0), (0, 1) and (1, 1) with unit weight, no window, no normalisation by path length and
no square root of the total. This is exactly what ``dtaidistance.dtw_ndim.distance(a, b,
inner_dist="euclidean")`` computes (its default ``"squared euclidean"`` differs: squared local
cost and a square root of the total). The kernels are compiled by numba and cached on disk
(``cache=True``), so only the first process after a change pays the compilation.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np
import numpy.typing as npt
from numba import prange

__all__ = ["as_sequences", "dtw", "pairwise_dtw"]


def _as_sequence(x: npt.ArrayLike, name: str) -> npt.NDArray[np.float64]:
    """One sequence as a C-contiguous float64 array of shape ``(length, d)``."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise TypeError(f"{name} must be an array of numbers; got {type(x).__name__}.") from e
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"{name} must have shape (length,) or (length, d); got shape {arr.shape}.")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"{name} must have at least one step and one dimension; got {arr.shape}.")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must contain only finite values; got NaN or inf.")
    return np.ascontiguousarray(arr)


def as_sequences(sequences: Sequence[npt.ArrayLike]) -> list[npt.NDArray[np.float64]]:
    """Validate a list of sequences and convert each to float64 of shape ``(length_i, d)``.

    Parameters
    ----------
    sequences : sequence of array-like, each of shape (length_i, d) or (length_i,)
        At least one sequence; every one with at least one step, the same ``d`` and only finite
        values. A 1-D sequence has ``d = 1``.

    Returns
    -------
    list of ndarray of shape (length_i, d)

    Raises
    ------
    ValueError
        On an empty list, an empty sequence, different ``d`` or a NaN/inf value.
    """
    if isinstance(sequences, np.ndarray) and sequences.ndim == 2:
        # A 2-D array is n sequences of length m with d = 1, not one sequence.
        sequences = list(sequences)
    if len(sequences) == 0:
        raise ValueError("sequences must contain at least one sequence; got an empty list.")
    out = [_as_sequence(s, f"sequences[{i}]") for i, s in enumerate(sequences)]
    dims = {s.shape[1] for s in out}
    if len(dims) > 1:
        first = out[0].shape[1]
        bad = next(i for i, s in enumerate(out) if s.shape[1] != first)
        raise ValueError(
            "sequences must all have the same vector dimension d; got d = "
            f"{first} for sequences[0] and d = {out[bad].shape[1]} for sequences[{bad}]."
        )
    return out


@numba.njit(cache=True, nogil=True)
def _dtw_rows(a: np.ndarray, b: np.ndarray, row: np.ndarray) -> float:  # pragma: no cover
    """DTW of ``a`` (n, d) and ``b`` (m, d) with one row buffer ``row`` of length >= m + 1."""
    n, m, d = a.shape[0], b.shape[0], a.shape[1]
    row[0] = 0.0
    for j in range(1, m + 1):
        row[j] = np.inf
    for i in range(n):
        diag = row[0]  # D(i, 0)
        row[0] = np.inf  # D(i + 1, 0)
        left = np.inf
        for j in range(m):
            c = 0.0
            for k in range(d):
                t = a[i, k] - b[j, k]
                c += t * t
            c = np.sqrt(c)
            up = row[j + 1]  # D(i, j + 1)
            best = diag
            if up < best:
                best = up
            if left < best:
                best = left
            left = c + best
            row[j + 1] = left
            diag = up
    return float(row[m])


@numba.njit(cache=True, nogil=True)
def _one_row(
    flat: np.ndarray, offsets: np.ndarray, i: int, out: np.ndarray, row: np.ndarray
) -> None:  # pragma: no cover
    """Sequence ``i`` against every later sequence, into both triangles of ``out``."""
    n = offsets.shape[0] - 1
    a = flat[offsets[i] : offsets[i + 1]]
    for j in range(i + 1, n):
        v = _dtw_rows(a, flat[offsets[j] : offsets[j + 1]], row)
        out[i, j] = v
        out[j, i] = v


@numba.njit(cache=True, parallel=True)
def _pairwise_kernel(
    flat: np.ndarray, offsets: np.ndarray, out: np.ndarray
) -> None:  # pragma: no cover
    """All pairs of the sequences ``flat[offsets[i]:offsets[i + 1]]`` into ``out`` (n, n)."""
    n = offsets.shape[0] - 1
    max_len = 0
    for i in range(n):
        max_len = max(max_len, offsets[i + 1] - offsets[i])
    # Row i has n - 1 - i pairs: rows k and n - 1 - k together make equal tasks.
    for k in prange((n + 1) // 2):
        row = np.empty(max_len + 1)
        _one_row(flat, offsets, k, out, row)
        if n - 1 - k != k:
            _one_row(flat, offsets, n - 1 - k, out, row)


def dtw(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
    """Dynamic time warping distance between two sequences of vectors.

    Local cost: the Euclidean distance between vectors (not squared); steps (1, 0), (0, 1),
    (1, 1) with unit weight; no window; no normalisation; no square root of the total (see the
    module docstring for the recurrence). Equal to ``dtaidistance.dtw_ndim.distance(a, b,
    inner_dist="euclidean")``.

    Parameters
    ----------
    a : array-like of shape (len_a, d) or (len_a,)
    b : array-like of shape (len_b, d) or (len_b,)
        1-D input is a sequence of scalars (``d = 1``).

    Returns
    -------
    float
        The DTW distance, >= 0, and 0 for identical sequences.

    Examples
    --------
    >>> dtw([1, 2, 3], [1, 2, 2, 3])
    0.0
    """
    x, y = as_sequences([a, b])
    return float(_dtw_rows(x, y, np.empty(y.shape[0] + 1)))


def pairwise_dtw(sequences: Sequence[npt.ArrayLike]) -> npt.NDArray[np.float64]:
    """Exact DTW between all pairs of variable-length sequences, in parallel.

    Same definition as :func:`dtw` (Euclidean local cost, unit steps, no window, no
    normalisation, no final square root). Only the upper triangle is computed; the result is
    mirrored, so it is exactly symmetric with a zero diagonal.

    Parameters
    ----------
    sequences : sequence of array-like, each of shape (length_i, d) or (length_i,)
        Every sequence has at least one step, the same ``d`` and finite values.

    Returns
    -------
    distances : ndarray of shape (n, n)

    Raises
    ------
    ValueError
        On an empty list, an empty sequence, different ``d`` or a NaN/inf value.
    """
    seqs = as_sequences(sequences)
    n = len(seqs)
    lengths = np.array([s.shape[0] for s in seqs], dtype=np.int64)
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(lengths, out=offsets[1:])
    flat = np.ascontiguousarray(np.concatenate(seqs, axis=0))
    out = np.zeros((n, n))
    _pairwise_kernel(flat, offsets, out)
    return out
