"""The compiled kernels of :mod:`embedding.edit_distances` (numba), imported on first use.

:mod:`embedding.edit_distances` holds the definitions, the validation and the data layout; this
module holds the loops, so that importing the distances does not import numba (whose import and,
on a fresh install, compilation cost seconds).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange

from smembed.embedding._edit_kinds import _DTW, _ERP


@numba.njit(cache=True, nogil=True, inline="always")
def _cost(a: np.ndarray, i: int, b: np.ndarray, j: int) -> float:  # pragma: no cover
    """Euclidean distance of ``a[i]`` and ``b[j]``, inlined into the loops that call it.

    As a plain call numba did not inline it, and every cell cost 4-6x more (ERP 20 against 3.5
    to 5 ns per cell single-threaded, TWED 33 against 7).
    """
    c = 0.0
    for k in range(a.shape[1]):
        t = a[i, k] - b[j, k]
        c += t * t
    return np.sqrt(c)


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
    """One distance with two row buffers.

    ``la, lb``: the length of every vector; ``sa, sb``: of every step ``x[i] - x[i-1]`` (``x[-1]
    = 0``); ``p1, p2``: (penalty, -) for DTW, (nu, lam) for TWED.
    """
    n, m = a.shape[0], b.shape[0]
    prev = np.empty(m + 1)
    cur = np.empty(m + 1)
    prev[0] = 0.0
    for j in range(1, m + 1):
        prev[j] = prev[j - 1] + lb[j - 1] if kind == _ERP else np.inf
    for i in range(1, n + 1):
        cur[0] = prev[0] + la[i - 1] if kind == _ERP else np.inf
        for j in range(1, m + 1):
            c = _cost(a, i - 1, b, j - 1)
            if kind == _DTW:
                best = prev[j - 1]
                if prev[j] + p1 < best:
                    best = prev[j] + p1
                if cur[j - 1] + p1 < best:
                    best = cur[j - 1] + p1
                cur[j] = c + best
            elif kind == _ERP:
                best = prev[j - 1] + c
                if prev[j] + la[i - 1] < best:
                    best = prev[j] + la[i - 1]
                if cur[j - 1] + lb[j - 1] < best:
                    best = cur[j - 1] + lb[j - 1]
                cur[j] = best
            else:  # TWED with time stamps 1, 2, ... and x[0] = 0 before the sequence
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
