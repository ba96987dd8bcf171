"""The compiled kernels of :mod:`embedding.edit_distances` (numba), imported on first use.

:mod:`embedding.edit_distances` holds the definitions, the validation and the data layout; this
module holds the loops, so that importing the distances does not import numba (whose import and,
on a fresh install, compilation cost seconds).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange

from smembed.embedding.edit_distances import _ERP, _TWED


@numba.njit(cache=True, nogil=True)
def _cost(a: np.ndarray, i: int, b: np.ndarray, j: int) -> float:  # pragma: no cover
    c = 0.0
    for k in range(a.shape[1]):
        t = a[i, k] - b[j, k]
        c += t * t
    return np.sqrt(c)


@numba.njit(cache=True, nogil=True)
def _rows(
    kind: int, a: np.ndarray, b: np.ndarray, la: np.ndarray, lb: np.ndarray, p1: float
) -> float:  # pragma: no cover
    """DTW with a penalty (``kind`` 0) or ERP (1) with one row buffer; :func:`_pair`'s result.

    The running ``left`` and ``diag`` stay in registers (as in ``_dtw_kernels._dtw_rows``): with
    two row buffers read and written through memory, the same recurrence ran 5x slower per cell.
    The operations and their order are :func:`_pair`'s, so the result is bit for bit the same.
    """
    n, m, d = a.shape[0], b.shape[0], a.shape[1]
    erp = kind == _ERP
    row = np.empty(m + 1)
    row[0] = 0.0
    for j in range(1, m + 1):
        row[j] = row[j - 1] + lb[j - 1] if erp else np.inf
    for i in range(n):
        diag = row[0]  # D(i, 0)
        left = diag + la[i] if erp else np.inf  # D(i + 1, 0)
        row[0] = left
        gap = la[i]
        for j in range(m):
            c = 0.0
            for k in range(d):
                t = a[i, k] - b[j, k]
                c += t * t
            c = np.sqrt(c)
            up = row[j + 1]  # D(i, j + 1)
            if erp:
                best = diag + c
                if up + gap < best:
                    best = up + gap
                if left + lb[j] < best:
                    best = left + lb[j]
            else:
                best = diag
                if up + p1 < best:
                    best = up + p1
                if left + p1 < best:
                    best = left + p1
                best = c + best
            row[j + 1] = best
            left = best
            diag = up
    return float(row[m])


@numba.njit(cache=True, nogil=True)
def _pair(
    kind: int,
    a: np.ndarray,
    b: np.ndarray,
    la: np.ndarray,
    lb: np.ndarray,
    sa: np.ndarray,
    sb: np.ndarray,
    p1: float,
    p2: float,
) -> float:  # pragma: no cover
    """One distance: DTW with a penalty and ERP by :func:`_rows`, TWED with two row buffers.

    ``la, lb``: the length of every vector; ``sa, sb``: of every step ``x[i] - x[i-1]`` (``x[-1]
    = 0``); ``p1, p2``: (penalty, -) for DTW, (-, -) for ERP, (nu, lam) for TWED.
    """
    if kind != _TWED:
        return _rows(kind, a, b, la, lb, p1)
    n, m = a.shape[0], b.shape[0]
    prev = np.empty(m + 1)
    cur = np.empty(m + 1)
    prev[0] = 0.0
    for j in range(1, m + 1):
        prev[j] = np.inf
    for i in range(1, n + 1):
        cur[0] = np.inf
        for j in range(1, m + 1):  # time stamps 1, 2, ... and x[0] = 0 before the sequence
            c = _cost(a, i - 1, b, j - 1)
            if i > 1 and j > 1:
                before = _cost(a, i - 2, b, j - 2)
            elif i > 1:
                before = la[i - 2]
            elif j > 1:
                before = lb[j - 2]
            else:
                before = 0.0
            best = prev[j - 1] + c + before + 2.0 * p1 * abs(i - j)
            if prev[j] + sa[i - 1] + p1 + p2 < best:
                best = prev[j] + sa[i - 1] + p1 + p2
            if cur[j - 1] + sb[j - 1] + p1 + p2 < best:
                best = cur[j - 1] + sb[j - 1] + p1 + p2
            cur[j] = best
        prev, cur = cur, prev
    return float(prev[m])


@numba.njit(cache=True, parallel=True)
def _all_pairs(
    kind: int,
    flat: np.ndarray,
    lengths: np.ndarray,
    steps: np.ndarray,
    offsets: np.ndarray,
    p1: float,
    p2: float,
    out: np.ndarray,
) -> None:  # pragma: no cover
    n = offsets.size - 1
    for i in prange(n):
        s, e = offsets[i], offsets[i + 1]
        for j in range(i + 1, n):
            t, f = offsets[j], offsets[j + 1]
            v = _pair(
                kind, flat[s:e], flat[t:f], lengths[s:e], lengths[t:f], steps[s:e], steps[t:f],
                p1, p2,
            )  # fmt: skip
            out[i, j] = v
            out[j, i] = v
