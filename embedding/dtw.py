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

import os
from collections.abc import Sequence

import numba
import numpy as np
import numpy.typing as npt
from numba import prange, types
from numba.core import cgutils
from numba.extending import intrinsic

# Numba's OpenMP threading layer keeps its workers spinning after a parallel region; beside
# torch (SB3 policies predict between our calls) that made a GridWorld rollout 10x slower
# (0.03 s -> 0.33 s on 2 cores). TBB and the workqueue layer let their workers sleep, and the
# kernels schedule their own work, so they lose nothing. A user's explicit choice wins.
if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(os.environ):
    numba.config.THREADING_LAYER_PRIORITY = ["tbb", "workqueue", "omp"]  # type: ignore[attr-defined]

__all__ = ["BlockedSequences", "as_sequences", "cdist_dtw", "dtw", "pairwise_dtw"]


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


@intrinsic
def _fetch_add(typingctx, counter, value):  # pragma: no cover
    """Atomically add ``value`` to ``counter[0]`` (an int64 array) and return the old value.

    Numba has no atomics on the CPU and its ``prange`` splits the iterations statically, so this
    counter is what lets threads take the next task when they are free (dynamic scheduling).
    """
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64):
        return None
    sig = types.int64(counter, types.int64)

    def codegen(context, builder, signature, args):
        array_type = signature.args[0]
        array = context.make_array(array_type)(context, builder, args[0])
        zero = context.get_constant(types.intp, 0)
        ptr = cgutils.get_item_pointer(context, builder, array_type, array, [zero])
        return builder.atomic_rmw("add", ptr, args[1], "monotonic")

    return sig, codegen


#: Below this many DP cells (~5 ms on one thread), pairwise_dtw stays on the calling thread:
#: waking the other threads costs ~0.1 ms on an idle machine and up to ~15 ms on a busy one.
SERIAL_BELOW = 5_000_000

#: Sequences compared at once against one sequence (SIMD lanes). 16 lets LLVM's loop vectoriser
#: (4 doubles per AVX2 register, interleaved) take the vector path; more only adds padding.
LANES = 16


@numba.njit(cache=True, nogil=True)
def _block_rows_2d(
    a: np.ndarray, block: np.ndarray, prev: np.ndarray, cur: np.ndarray, left: np.ndarray
) -> np.ndarray:  # pragma: no cover
    """DTW of ``a`` (n, 2) against the ``lanes`` sequences of ``block`` (m, 2, lanes).

    ``prev`` and ``cur`` hold at least ``m + 1`` rows of ``lanes``; the row buffer holding
    ``D(n, :)`` is returned (entry ``[m_w, w]`` is lane ``w``'s distance if its length is
    ``m_w``; columns past ``m_w`` never feed back into earlier ones, so padding is harmless).
    The lane loop is innermost and free of loop-carried dependences, so it vectorises; ``left``
    is its own array (not ``cur[j]``) so that LLVM's run-time alias checks pass.
    """
    n, m, lanes = a.shape[0], block.shape[0], block.shape[2]
    for w in range(lanes):
        prev[0, w] = 0.0
    for j in range(1, m + 1):
        for w in range(lanes):
            prev[j, w] = np.inf
    for i in range(n):
        a0, a1 = a[i, 0], a[i, 1]
        for w in range(lanes):
            left[w] = np.inf  # D(i + 1, 0)
            cur[0, w] = np.inf  # read as D(i + 1, 0) by the next row, after the swap
        for j in range(m):
            b0, b1 = block[j, 0], block[j, 1]
            diag, up, out = prev[j], prev[j + 1], cur[j + 1]
            for w in range(lanes):
                t0 = a0 - b0[w]
                t1 = a1 - b1[w]
                best = diag[w]
                if up[w] < best:
                    best = up[w]
                if left[w] < best:
                    best = left[w]
                v = np.sqrt(t0 * t0 + t1 * t1) + best
                out[w] = v
                left[w] = v
        prev, cur = cur, prev
    return prev


@numba.njit(cache=True, nogil=True)
def _block_rows(
    a: np.ndarray,
    block: np.ndarray,
    prev: np.ndarray,
    cur: np.ndarray,
    left: np.ndarray,
    acc: np.ndarray,
) -> np.ndarray:  # pragma: no cover
    """:func:`_block_rows_2d` for any ``d`` (``block`` of shape (m, d, lanes))."""
    n, m, d, lanes = a.shape[0], block.shape[0], block.shape[1], block.shape[2]
    for w in range(lanes):
        prev[0, w] = 0.0
    for j in range(1, m + 1):
        for w in range(lanes):
            prev[j, w] = np.inf
    for i in range(n):
        for w in range(lanes):
            left[w] = np.inf  # D(i + 1, 0)
            cur[0, w] = np.inf  # read as D(i + 1, 0) by the next row, after the swap
        for j in range(m):
            for w in range(lanes):
                acc[w] = 0.0
            for k in range(d):
                ak, bk = a[i, k], block[j, k]
                for w in range(lanes):
                    t = ak - bk[w]
                    acc[w] += t * t
            diag, up, out = prev[j], prev[j + 1], cur[j + 1]
            for w in range(lanes):
                best = diag[w]
                if up[w] < best:
                    best = up[w]
                if left[w] < best:
                    best = left[w]
                v = np.sqrt(acc[w]) + best
                out[w] = v
                left[w] = v
        prev, cur = cur, prev
    return prev


@numba.njit(cache=True, nogil=True)
def _run_tasks(
    flat: np.ndarray,
    offsets: np.ndarray,
    order: np.ndarray,
    blocks: np.ndarray,
    block_offsets: np.ndarray,
    block_lengths: np.ndarray,
    tasks: np.ndarray,
    counter: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover
    """Take tasks from ``counter`` until none is left; write their distances into ``out``.

    ``order`` sorts the sequences by length; block ``b`` holds sorted positions
    ``b * lanes ... b * lanes + lanes - 1``, laid out (m_b, d, lanes) at
    ``blocks[block_offsets[b]:block_offsets[b + 1]]``, where ``m_b`` is the longest of them, and
    ``block_lengths[b, w]`` is lane ``w``'s length. Task ``tasks[k]`` is one sorted position
    against all blocks from its own on (only the later positions are written, in both
    triangles of ``out``).
    """
    n, d = order.shape[0], flat.shape[1]
    n_blocks, lanes = block_lengths.shape
    max_m = 0
    for b in range(n_blocks):
        max_m = max(max_m, (block_offsets[b + 1] - block_offsets[b]) // (d * lanes))
    prev = np.empty((max_m + 1, lanes))
    cur = np.empty((max_m + 1, lanes))
    left = np.empty(lanes)
    acc = np.empty(lanes)
    while True:
        k: int = _fetch_add(counter, 1)  # type: ignore[call-arg]  # typingctx is implicit
        if k >= tasks.shape[0]:
            break
        t = tasks[k]
        p = order[t]
        a = flat[offsets[p] : offsets[p + 1]]
        for b in range(t // lanes, n_blocks):
            m = (block_offsets[b + 1] - block_offsets[b]) // (d * lanes)
            block = blocks[block_offsets[b] : block_offsets[b + 1]].reshape((m, d, lanes))
            if d == 2:
                last = _block_rows_2d(a, block, prev, cur, left)
            else:
                last = _block_rows(a, block, prev, cur, left, acc)
            for w in range(lanes):
                q = b * lanes + w
                if t < q < n:
                    v = last[block_lengths[b, w], w]
                    out[p, order[q]] = v
                    out[order[q], p] = v


@numba.njit(cache=True, parallel=True)
def _run_tasks_parallel(
    flat: np.ndarray,
    offsets: np.ndarray,
    order: np.ndarray,
    blocks: np.ndarray,
    block_offsets: np.ndarray,
    block_lengths: np.ndarray,
    tasks: np.ndarray,
    n_workers: int,
    out: np.ndarray,
) -> None:  # pragma: no cover
    """:func:`_run_tasks` on ``n_workers`` threads sharing one counter.

    Each thread takes the next task (most work first) when it is free, so a thread slowed down
    by other processes does not hold the others up, as ``prange``'s static split would.
    """
    counter = np.zeros(1, dtype=np.int64)
    for _ in prange(n_workers):
        _run_tasks(flat, offsets, order, blocks, block_offsets, block_lengths, tasks, counter, out)


@numba.njit(cache=True, nogil=True)
def _run_cross(
    flat: np.ndarray,
    offsets: np.ndarray,
    order: np.ndarray,
    blocks: np.ndarray,
    block_offsets: np.ndarray,
    block_lengths: np.ndarray,
    tasks: np.ndarray,
    counter: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover
    """Rows against columns: take row blocks from ``counter``; write ``out[row, column]``.

    The columns are ``flat[offsets[j]:offsets[j + 1]]``; the rows are blocked as in
    :func:`_run_tasks` (``order``, ``blocks``, ``block_offsets``, ``block_lengths``). Task
    ``tasks[k]`` is one row block against every column.
    """
    n, d = order.shape[0], flat.shape[1]
    n_blocks, lanes = block_lengths.shape
    max_m = 0
    for b in range(n_blocks):
        max_m = max(max_m, (block_offsets[b + 1] - block_offsets[b]) // (d * lanes))
    prev = np.empty((max_m + 1, lanes))
    cur = np.empty((max_m + 1, lanes))
    left = np.empty(lanes)
    acc = np.empty(lanes)
    while True:
        k: int = _fetch_add(counter, 1)  # type: ignore[call-arg]  # typingctx is implicit
        if k >= tasks.shape[0]:
            break
        b = tasks[k]
        m = (block_offsets[b + 1] - block_offsets[b]) // (d * lanes)
        block = blocks[block_offsets[b] : block_offsets[b + 1]].reshape((m, d, lanes))
        for j in range(offsets.shape[0] - 1):
            a = flat[offsets[j] : offsets[j + 1]]
            if d == 2:
                last = _block_rows_2d(a, block, prev, cur, left)
            else:
                last = _block_rows(a, block, prev, cur, left, acc)
            for w in range(lanes):
                q = b * lanes + w
                if q < n:
                    out[order[q], j] = last[block_lengths[b, w], w]


@numba.njit(cache=True, parallel=True)
def _run_cross_parallel(
    flat: np.ndarray,
    offsets: np.ndarray,
    order: np.ndarray,
    blocks: np.ndarray,
    block_offsets: np.ndarray,
    block_lengths: np.ndarray,
    tasks: np.ndarray,
    n_workers: int,
    out: np.ndarray,
) -> None:  # pragma: no cover
    """:func:`_run_cross` on ``n_workers`` threads sharing one counter."""
    counter = np.zeros(1, dtype=np.int64)
    for _ in prange(n_workers):
        _run_cross(flat, offsets, order, blocks, block_offsets, block_lengths, tasks, counter, out)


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
    normalisation, no final square root), with the same floating-point operations in the same
    order, so the entries equal ``dtw(sequences[i], sequences[j])`` and dtaidistance's
    ``inner_dist="euclidean"`` (the tests check 1e-12 relative; ``smembed bench dtw`` prints the
    largest difference of its run). Only the upper triangle is computed and mirrored:
    the result is exactly symmetric with a zero diagonal.

    How it is fast: the sequences are sorted by length and grouped in blocks of
    :data:`LANES`; one sequence is compared with a whole block at once, the block's sequences
    side by side in memory, so the inner loop runs across pairs (no dependence between
    iterations) and vectorises, instead of along a row where each cell waits for its left
    neighbour. The cost is then bound by the square roots of the local costs. Threads (numba's,
    ``numba.set_num_threads`` sets how many) take one sequence's blocks at a time, biggest first.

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
    rows = BlockedSequences(as_sequences(sequences))
    n, lengths, order = rows.n, rows.lengths, rows.order
    flat, offsets = _flatten(rows.sequences)
    block_m = rows.block_lengths.max(axis=1)
    # Work of the task of sorted position t: its length times the cells of the blocks after it.
    after = np.cumsum((block_m * LANES)[::-1])[::-1]
    work = lengths[order] * after[np.arange(n) // LANES]
    tasks = np.argsort(-work, kind="stable")
    out = np.zeros((n, n))
    args = (flat, offsets, order, rows.blocks, rows.block_offsets, rows.block_lengths, tasks)
    n_workers = min(n, numba.get_num_threads())
    if n_workers == 1 or work.sum() < SERIAL_BELOW:
        _run_tasks(*args, np.zeros(1, dtype=np.int64), out)
    else:
        _run_tasks_parallel(*args, n_workers, out)
    return out


def _flatten(
    seqs: Sequence[npt.NDArray[np.float64]],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Concatenated sequences and their offsets (``n + 1``)."""
    offsets = np.zeros(len(seqs) + 1, dtype=np.int64)
    np.cumsum([s.shape[0] for s in seqs], out=offsets[1:])
    return np.ascontiguousarray(np.concatenate(seqs, axis=0)), offsets


class BlockedSequences:
    """Validated sequences laid out for the kernels: sorted by length, in blocks of :data:`LANES`.

    Block ``b`` holds the sequences at sorted positions ``b * LANES ... b * LANES + LANES - 1``,
    padded with zeros to the longest of them and stored (m_b, d, LANES), so that one sequence is
    compared with a whole block at once. Building it costs a pass over the data; keep it to
    compare the same rows with many columns (:meth:`distances_to`, landmark selection).

    Parameters
    ----------
    sequences : list of ndarray of shape (length_i, d)
        Already validated (:func:`as_sequences`).
    """

    def __init__(self, sequences: list[npt.NDArray[np.float64]]) -> None:
        self.sequences = sequences
        n, d = len(sequences), sequences[0].shape[1]
        self.n, self.d = n, d
        self.lengths = np.array([s.shape[0] for s in sequences], dtype=np.int64)
        self.order = np.argsort(self.lengths, kind="stable")
        n_blocks = -(-n // LANES)
        self.block_lengths = np.zeros((n_blocks, LANES), dtype=np.int64)
        self.block_lengths.flat[:n] = self.lengths[self.order]
        block_m = self.block_lengths.max(axis=1)
        self.block_offsets = np.zeros(n_blocks + 1, dtype=np.int64)
        np.cumsum(block_m * d * LANES, out=self.block_offsets[1:])
        self.blocks = np.zeros(self.block_offsets[-1])
        for b in range(n_blocks):
            lo, hi = self.block_offsets[b], self.block_offsets[b + 1]
            view = self.blocks[lo:hi].reshape(block_m[b], d, LANES)
            for lane, p in enumerate(self.order[b * LANES : (b + 1) * LANES]):
                view[: self.lengths[p], :, lane] = sequences[p]
        # Longest blocks first, so that the last tasks are short.
        self._tasks = np.argsort(-block_m, kind="stable")
        self._cells_per_column = float(block_m.sum() * LANES)

    def distances_to(self, columns: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
        """DTW from every row sequence to every sequence of ``columns`` (validated, same ``d``).

        Returns
        -------
        ndarray of shape (n, len(columns))
        """
        flat, offsets = _flatten(columns)
        out = np.zeros((self.n, len(columns)))
        args = (
            flat,
            offsets,
            self.order,
            self.blocks,
            self.block_offsets,
            self.block_lengths,
            self._tasks,
        )
        n_workers = min(len(self._tasks), numba.get_num_threads())
        if n_workers == 1 or self._cells_per_column * flat.shape[0] < SERIAL_BELOW:
            _run_cross(*args, np.zeros(1, dtype=np.int64), out)
        else:
            _run_cross_parallel(*args, n_workers, out)
        return out


def cdist_dtw(
    sequences: Sequence[npt.ArrayLike], others: Sequence[npt.ArrayLike]
) -> npt.NDArray[np.float64]:
    """Exact DTW from each of ``sequences`` to each of ``others`` (``scipy``'s ``cdist`` shape).

    Same definition and floating-point operations as :func:`dtw`, so entry ``[i, j]`` equals
    ``dtw(sequences[i], others[j])`` bit for bit. Built for many rows and few columns (all
    trajectories against the landmarks of :mod:`embedding.landmark`): the rows are blocked as
    in :func:`pairwise_dtw` and the threads take one row block at a time (against every column),
    so the work is parallel over rows.

    Parameters
    ----------
    sequences : sequence of array-like, each of shape (length_i, d) or (length_i,)
    others : sequence of array-like, each of shape (length_j, d) or (length_j,)
        The same ``d`` as ``sequences``.

    Returns
    -------
    distances : ndarray of shape (len(sequences), len(others))

    Raises
    ------
    ValueError
        On an empty list, an empty sequence, different ``d`` or a NaN/inf value.
    """
    rows = as_sequences(sequences)
    columns = as_sequences(others)
    if columns[0].shape[1] != rows[0].shape[1]:
        raise ValueError(
            f"others must have the vector dimension of sequences, d = {rows[0].shape[1]}; got "
            f"d = {columns[0].shape[1]}."
        )
    return BlockedSequences(rows).distances_to(columns)
