"""All-pairs DTW, DTW with a penalty and ERP in numpy, for work too small to wait for numba.

The compiled kernels (:mod:`embedding._dtw_kernels`, :mod:`embedding._edit_kernels`) take 5 to
15 s to compile on a fresh install. Below a size (:data:`embedding.dtw.NUMPY_BELOW`) and until
another process has put them in numba's cache (:func:`embedding.dtw.compiled_ready`), the same
recurrences run here: the dynamic programme is swept by anti-diagonals (cells with ``i + j = s``
depend only on the two diagonals before), vectorised over the cells of a diagonal and over all
pairs at once, so the Python loop has ``2 * longest`` iterations. Each cell takes the same
floating-point operations as the kernels (the local cost is ``sqrt`` of the squared differences
summed in coordinate order from 0; a cell adds it to the minimum of its candidates, as the kernels
do), so the distances are the same bits; the tests check that.

Why hand-written: no library computes these over many pairs without compiling (dtaidistance
has no ERP, and its pairwise DTW needs its C extension per pair); it is a few dozen lines of
numpy that exist only to avoid a compilation wait.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

#: Recurrences: the paper's DTW, DTW charging ``penalty`` per non-diagonal step, and edit
#: distance with real penalty (gap 0). See :mod:`embedding.edit_distances` for the definitions.
KINDS = ("dtw", "dtw-penalty", "erp")

#: Pairs swept at once: a few arrays of ``longest * CHUNK`` floats, which stay in the caches.
CHUNK = 1024


def pairwise(
    seqs: list[npt.NDArray[np.float64]], kind: str = "dtw", penalty: float = 0.0
) -> npt.NDArray[np.float64]:
    """Distances between all pairs of validated sequences (a symmetric matrix, zero diagonal).

    Parameters
    ----------
    seqs : list of ndarray of shape (length_i, d)
        Validated (:func:`embedding.dtw.as_sequences`).
    kind : {"dtw", "dtw-penalty", "erp"}
    penalty : float
        The cost of a non-diagonal step of ``"dtw-penalty"``.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}; got {kind!r}.")
    n, d = len(seqs), seqs[0].shape[1]
    lengths = np.array([x.shape[0] for x in seqs], dtype=np.int64)
    m = int(lengths.max())
    padded = np.zeros((n, m, d))
    norms = np.zeros((n, m))
    for i, x in enumerate(seqs):
        padded[i, : x.shape[0]] = x
        if kind == "erp":
            norms[i, : x.shape[0]] = np.linalg.norm(x, axis=1)
    rows, cols = np.triu_indices(n, 1)
    result = np.empty(len(rows))
    for lo in range(0, len(rows), CHUNK):
        r, c = rows[lo : lo + CHUNK], cols[lo : lo + CHUNK]
        result[lo : lo + CHUNK] = _sweep(
            padded[r], padded[c], norms[r], norms[c], lengths[r], lengths[c], kind, penalty
        )
    out = np.zeros((n, n))
    out[rows, cols] = result
    out[cols, rows] = result
    return out


def _sweep(
    a: npt.NDArray[np.float64],
    b: npt.NDArray[np.float64],
    na: npt.NDArray[np.float64],
    nb: npt.NDArray[np.float64],
    la: npt.NDArray[np.int64],
    lb: npt.NDArray[np.int64],
    kind: str,
    penalty: float,
) -> npt.NDArray[np.float64]:
    """``D(la[p], lb[p])`` of pair ``p`` of ``a[p]`` (m, d) and ``b[p]``, zero-padded to ``m``.

    ``na``, ``nb``: the length of every vector (ERP's deletion costs). A diagonal is an array
    ``(m + 1, P)`` indexed by ``i`` (cell ``(i, s - i)``); cells past a pair's own lengths only
    feed cells past them, so the padding never reaches ``D(la, lb)``.
    """
    pairs, m = a.shape[0], a.shape[1]
    a_t = np.ascontiguousarray(a.transpose(1, 2, 0))  # (m, d, P): a_t[i - 1] is a[i - 1]
    b_r = np.ascontiguousarray(b.transpose(1, 2, 0)[::-1])  # reversed: b_r[m - j] is b[j - 1]
    na_t, nb_r = np.ascontiguousarray(na.T), np.ascontiguousarray(nb.T[::-1])
    if kind == "erp":  # D(i, 0) and D(0, j): running sums, in order, as the kernels add them
        edge_a, edge_b = np.cumsum(na.T, axis=0), np.cumsum(nb.T, axis=0)
    before, last, cur = (np.full((m + 1, pairs), np.inf) for _ in range(3))
    cost, tmp = np.empty((m, pairs)), np.empty((m, pairs))
    before[0] = 0.0  # diagonal 0: D(0, 0)
    if kind == "erp":  # diagonal 1: D(0, 1) and D(1, 0)
        last[0], last[1] = edge_b[0], edge_a[0]
    result = np.empty(pairs)
    end = la + lb
    for s in range(2, 2 * m + 1):
        lo, hi = max(1, s - m), min(m, s - 1)  # interior cells (i, s - i), 1 <= i, j <= m
        w = hi - lo + 1
        ai = a_t[lo - 1 : hi]  # a[i - 1] for i = lo..hi
        bj = b_r[m - s + lo : m - s + hi + 1]  # b[j - 1] for j = s - lo..s - hi
        c, t = cost[:w], tmp[:w]
        _local_cost(ai, bj, c, t)
        diag, up, left = before[lo - 1 : hi], last[lo - 1 : hi], last[lo : hi + 1]
        out = cur[lo : hi + 1]
        if kind == "erp":
            deletions = (na_t[lo - 1 : hi], nb_r[m - s + lo : m - s + hi + 1])
            _erp_step(diag, up, left, deletions, c, t, out)
        else:
            _dtw_step(diag, up, left, c, t, out, penalty if kind == "dtw-penalty" else None)
        # The boundary cells (0, s) and (s, 0), read by the next two diagonals.
        if s <= m:
            if kind == "erp":
                cur[0], cur[s] = edge_b[s - 1], edge_a[s - 1]
            else:
                cur[0], cur[s] = np.inf, np.inf
        done = np.flatnonzero(end == s)
        result[done] = cur[la[done], done]
        before, last, cur = last, cur, before
    return result


def _local_cost(
    ai: npt.NDArray[np.float64],
    bj: npt.NDArray[np.float64],
    c: npt.NDArray[np.float64],
    t: npt.NDArray[np.float64],
) -> None:
    """Write the Euclidean distances of the rows of ``ai`` and ``bj`` (w, d) into ``c`` (w,).

    ``t`` is scratch of the same shape. The squares are summed from the first coordinate on, in
    order, as the compiled kernels sum them, so the bits agree.
    """
    np.subtract(ai[:, 0], bj[:, 0], out=c)
    np.multiply(c, c, out=c)  # 0 + t * t is t * t: the kernels' sum from 0, in order
    for k in range(1, ai.shape[1]):
        np.subtract(ai[:, k], bj[:, k], out=t)
        np.multiply(t, t, out=t)
        np.add(c, t, out=c)
    np.sqrt(c, out=c)


def _dtw_step(
    diag: npt.NDArray[np.float64],
    up: npt.NDArray[np.float64],
    left: npt.NDArray[np.float64],
    c: npt.NDArray[np.float64],
    t: npt.NDArray[np.float64],
    out: npt.NDArray[np.float64],
    penalty: float | None,
) -> None:
    """``out = c + min(diag, up [+ penalty], left [+ penalty])`` (``t``: scratch)."""
    if penalty is None:
        np.minimum(diag, up, out=t)
        np.minimum(t, left, out=t)
        np.add(c, t, out=out)
        return
    np.add(up, penalty, out=t)
    np.minimum(diag, t, out=t)
    np.add(left, penalty, out=out)
    np.minimum(t, out, out=t)
    np.add(c, t, out=out)


def _erp_step(
    diag: npt.NDArray[np.float64],
    up: npt.NDArray[np.float64],
    left: npt.NDArray[np.float64],
    deletions: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]],
    c: npt.NDArray[np.float64],
    t: npt.NDArray[np.float64],
    out: npt.NDArray[np.float64],
) -> None:
    """``out = min(diag + c, up + |a_i|, left + |b_j|)`` (ERP; ``c`` and ``t``: scratch after)."""
    np.add(diag, c, out=t)
    np.add(up, deletions[0], out=c)
    np.minimum(t, c, out=t)
    np.add(left, deletions[1], out=c)
    np.minimum(t, c, out=out)
