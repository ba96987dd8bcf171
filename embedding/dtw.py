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
cost and a square root of the total). The kernels (:mod:`embedding._dtw_kernels`) are compiled
by numba and cached on disk (``cache=True``), so only the first process after a change pays the
compilation; small all-pairs work runs the same operations in numpy until they are loaded
(:data:`NUMPY_BELOW`, :func:`compiled_ready`), so that wait never falls on a small measurement.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "BlockedSequences",
    "as_sequences",
    "cdist_dtw",
    "compiled_ready",
    "dtw",
    "pairwise_dtw",
]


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


#: Below this many DP cells (~5 ms on one thread), pairwise_dtw stays on the calling thread:
#: waking the other threads costs ~0.1 ms on an idle machine and up to ~15 ms on a busy one.
SERIAL_BELOW = 5_000_000

#: Sequences compared at once against one sequence (SIMD lanes). 16 lets LLVM's loop vectoriser
#: (4 doubles per AVX2 register, interleaved) take the vector path; more only adds padding.
LANES = 16


#: Below this estimated cost (``max_length**2 * (pairs + 1000)``, about 0.5 s of numpy on one
#: core; and at most :data:`NUMPY_MAX_PAIRS` pairs), :func:`pairwise_dtw` (and the ERP and
#: penalised DTW of :mod:`embedding.edit_distances`) run the DP in numpy
#: (:mod:`embedding._diagonal`) until the compiled kernels are ready (:func:`compiled_ready`):
#: the same floating-point operations, so the same bits, without waiting for numba to import and
#: compile (5-15 s on a fresh install). A default ``smembed train`` checkpoint stays below it,
#: untrained policies' 100-step trajectories included.
NUMPY_BELOW = 100_000_000
#: Above this many pairs (about 630 sequences) the compiled kernel is used whatever the cost.
NUMPY_MAX_PAIRS = 200_000

#: What the warm-up process compiles into numba's cache: every kernel a default measurement
#: runs (the paper's DTW on one thread and on several, and the graded measure's ERP).
_WARM_UP = (
    "import numpy as np\n"
    "from smembed.embedding import dtw, edit_distances\n"
    "rng = np.random.default_rng(0)\n"
    "seqs = [rng.standard_normal((3, 2)) for _ in range(3)]\n"
    "dtw._compiled_pairwise(seqs)\n"
    "dtw.SERIAL_BELOW = 0\n"
    "dtw._compiled_pairwise(seqs)\n"
    "edit_distances._compiled_pairwise(edit_distances._ERP, seqs, 0.0, 0.0)\n"
    "dtw._ready_marker().touch()\n"
)
_state: dict[str, Any] = {"ready": False, "process": None}


def _kernels() -> ModuleType:
    """Return the compiled kernels, imported (numba, and the on-disk cache) on first use."""
    from smembed.embedding import _dtw_kernels

    return _dtw_kernels


def numpy_first(seqs: list[npt.NDArray[np.float64]]) -> bool:
    """Whether all-pairs work on ``seqs`` should run in numpy now (small, kernels not ready)."""
    longest = max(x.shape[0] for x in seqs)
    pairs = len(seqs) * (len(seqs) - 1) // 2
    small = pairs <= NUMPY_MAX_PAIRS and longest * longest * (pairs + 1000) < NUMPY_BELOW
    return small and not compiled_ready()


def _ready_marker() -> Path:
    """Return the file the warm-up process leaves beside numba's cache once it is filled.

    Its name holds a hash of the kernels' source, numba's version and Python's, so a changed
    kernel or an upgrade is not taken for a warm cache. The folder is where numba caches these
    modules: ``NUMBA_CACHE_DIR`` if set, else their ``__pycache__``.
    """
    here = Path(__file__).parent
    key = hashlib.sha1()
    for name in ("_dtw_kernels.py", "_edit_kernels.py"):
        key.update((here / name).read_bytes())
    key.update(importlib.metadata.version("numba").encode() + sys.version.encode())
    root = os.environ.get("NUMBA_CACHE_DIR")
    folder = Path(root) if root else here / "__pycache__"
    return folder / f"smembed-kernels-{key.hexdigest()[:16]}.ready"


def compiled_ready(start: bool = True) -> bool:
    """Whether :func:`pairwise_dtw` should use the compiled kernel for small work now.

    True once the kernel has run in this process. Before that, the first call starts a separate
    Python process (``start``) that loads the kernels (:data:`_WARM_UP`), compiling them into
    numba's on-disk cache if they are not there (on another core, without holding this
    process's GIL); once that process has finished, this returns True and the next call loads
    the kernels from the cache (about 0.5 s, once). Until then small work runs in numpy, so no
    measurement waits for a compilation. A process that finds the warm-up's marker
    (:func:`_ready_marker`: a previous warm-up filled the cache with these very kernels) loads
    them at once and starts no process.
    """
    if _state["ready"]:
        return True
    proc = _state["process"]
    if proc is None:
        try:
            warm = _ready_marker().exists()
        except OSError:
            warm = False
        if warm:
            _state["ready"] = True
            return True
        if start:
            _state["process"] = subprocess.Popen(
                [sys.executable, "-c", _WARM_UP],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        return False
    return proc.poll() is not None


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
    return float(_kernels()._dtw_rows(x, y, np.empty(y.shape[0] + 1)))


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
    seqs = as_sequences(sequences)
    if numpy_first(seqs):
        return _numpy_pairwise(seqs)
    out = _compiled_pairwise(seqs)
    _state["ready"] = True
    return out


def _compiled_pairwise(seqs: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
    """:func:`pairwise_dtw` through the compiled kernels."""
    n = len(seqs)
    rows = BlockedSequences(seqs)
    lengths, order = rows.lengths, rows.order
    flat, offsets = _flatten(rows.sequences)
    block_m = rows.block_lengths.max(axis=1)
    # Work of the task of sorted position t: its length times the cells of the blocks after it.
    after = np.cumsum((block_m * LANES)[::-1])[::-1]
    work = lengths[order] * after[np.arange(n) // LANES]
    tasks = np.argsort(-work, kind="stable")
    out = np.zeros((n, n))
    args = (flat, offsets, order, rows.blocks, rows.block_offsets, rows.block_lengths, tasks)
    k = _kernels()
    n_workers = min(n, k.get_num_threads())
    if n_workers == 1 or work.sum() < SERIAL_BELOW:
        k._run_tasks(*args, np.zeros(1, dtype=np.int64), out)
    else:
        k._run_tasks_parallel(*args, n_workers, out)
    return out


def _numpy_pairwise(seqs: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
    """:func:`pairwise_dtw` in numpy (:mod:`embedding._diagonal`): the same bits, no compilation."""
    from smembed.embedding import _diagonal

    return _diagonal.pairwise(seqs, "dtw")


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
        k = _kernels()
        n_workers = min(len(self._tasks), k.get_num_threads())
        if n_workers == 1 or self._cells_per_column * flat.shape[0] < SERIAL_BELOW:
            k._run_cross(*args, np.zeros(1, dtype=np.int64), out)
        else:
            k._run_cross_parallel(*args, n_workers, out)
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
