"""The compiled DTW kernels (numba), imported only when a computation is large enough to need them.

:mod:`embedding.dtw` holds the definition, the validation and the data layout; this module holds
the loops. Importing numba and loading (or, on a fresh install, compiling) these kernels costs
0.5 to 5 s, so :mod:`embedding.dtw` imports this module on first use, and only for work above
:data:`embedding.dtw.NUMPY_BELOW` or once another process has compiled it (smaller work runs the
same operations in numpy, :mod:`embedding._diagonal`).
"""

from __future__ import annotations

import os

import numba
import numpy as np
from numba import prange, types
from numba.core import cgutils
from numba.extending import intrinsic

# Numba's OpenMP threading layer keeps its workers spinning after a parallel region; beside
# torch (SB3 policies predict between our calls) that made a GridWorld rollout 10x slower
# (0.03 s -> 0.33 s on 2 cores). TBB and the workqueue layer let their workers sleep, and the
# kernels schedule their own work, so they lose nothing. A user's explicit choice wins.
if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(os.environ):
    numba.config.THREADING_LAYER_PRIORITY = ["tbb", "workqueue", "omp"]  # type: ignore[attr-defined]


def get_num_threads() -> int:
    """Numba's thread count (``numba.set_num_threads`` sets it)."""
    return int(numba.get_num_threads())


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
def _buffers(
    block_offsets: np.ndarray, d: int, lanes: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
    """Row buffers ``prev``, ``cur`` (longest block + 1 rows of ``lanes``), ``left``, ``acc``."""
    max_m = 0
    for b in range(block_offsets.shape[0] - 1):
        max_m = max(max_m, (block_offsets[b + 1] - block_offsets[b]) // (d * lanes))
    prev = np.empty((max_m + 1, lanes))
    cur = np.empty((max_m + 1, lanes))
    return prev, cur, np.empty(lanes), np.empty(lanes)


@numba.njit(cache=True, nogil=True)
def _block(
    blocks: np.ndarray, block_offsets: np.ndarray, b: int, d: int, lanes: int
) -> np.ndarray:  # pragma: no cover
    """Block ``b`` as an (m_b, d, lanes) view."""
    m = (block_offsets[b + 1] - block_offsets[b]) // (d * lanes)
    return blocks[block_offsets[b] : block_offsets[b + 1]].reshape((m, d, lanes))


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
    prev, cur, left, acc = _buffers(block_offsets, d, lanes)
    while True:
        k: int = _fetch_add(counter, 1)  # type: ignore[call-arg]  # typingctx is implicit
        if k >= tasks.shape[0]:
            break
        t = tasks[k]
        p = order[t]
        a = flat[offsets[p] : offsets[p + 1]]
        for b in range(t // lanes, n_blocks):
            block = _block(blocks, block_offsets, b, d, lanes)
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
    lanes = block_lengths.shape[1]
    prev, cur, left, acc = _buffers(block_offsets, d, lanes)
    while True:
        k: int = _fetch_add(counter, 1)  # type: ignore[call-arg]  # typingctx is implicit
        if k >= tasks.shape[0]:
            break
        b = tasks[k]
        block = _block(blocks, block_offsets, b, d, lanes)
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
