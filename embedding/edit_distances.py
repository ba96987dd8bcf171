"""Trajectory distances that charge for repeating a step, and a treatment of capped trajectories.

The paper's DTW (:mod:`embedding.dtw`) charges nothing for repeating a step: ``E E N W W W``
and ``E N N W W W`` are at distance 0, so starts whose shortest paths differ only in where a run
is longer alias each other. The distances here charge for it:

``dtw_penalty(a, b, penalty)``
    DTW with a cost ``penalty`` for every non-diagonal step (dtaidistance's ``penalty``; with
    ``inner_dist="euclidean"`` it computes the same)::

        D(i, j) = c(i-1, j-1) + min(D(i-1, j-1), D(i-1, j) + penalty, D(i, j-1) + penalty)

``erp(a, b)``
    Edit distance with real penalty (Chen & Ng, VLDB 2004) with the gap ``g = 0`` (standing
    still): a step matched to nothing costs its own length, ``||a[i]||``. A metric.

``twed(a, b, nu, lam)``
    Time-warp edit distance (Marteau, IEEE TPAMI 2009) with time stamps ``0, 1, 2, ...``:
    deletions cost ``||x[i] - x[i-1]|| + nu + lam``, a match
    ``||a[i] - b[j]|| + ||a[i-1] - b[j-1]|| + 2 nu |i - j|``. A metric.

Local costs are Euclidean (not squared), there is no window and no normalisation.

:func:`cut_cycles` is a treatment of the trajectories that did not reach the goal: a
deterministic policy in a deterministic world that has not arrived repeats a cycle until the
step cap, and that repetition, not the geometry, then dominates any distance. It keeps the steps
up to the end of the first full cycle (found from the actions alone).

Why hand-written: dtaidistance has DTW with a penalty but no ERP or TWED, and its pairwise
``dtw_ndim`` is several times slower than these kernels at our sizes; tslearn and sktime are
heavy dependencies for three recurrences. The kernels (:mod:`embedding._edit_kernels`) are
compiled by numba (``cache=True``) and run over all pairs in parallel; as for the paper's DTW,
small all-pairs DTW-with-penalty and ERP work runs the same operations in numpy
(:mod:`embedding._diagonal`) until another process has compiled them
(:func:`embedding.dtw.numpy_first`), so importing this module does not import numba.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType

import numpy as np
import numpy.typing as npt

from smembed.embedding import dtw
from smembed.embedding._edit_kinds import _DTW, _ERP, _TWED
from smembed.embedding.dtw import as_sequences

__all__ = [
    "cut_cycles",
    "dtw_penalty",
    "erp",
    "pairwise_dtw_penalty",
    "pairwise_erp",
    "pairwise_twed",
    "twed",
]

#: The recurrences that also run in numpy (:mod:`embedding._diagonal`), by kind.
_NUMPY_KINDS = {_DTW: "dtw-penalty", _ERP: "erp"}


def _kernels() -> ModuleType:
    """Return the compiled kernels, imported (numba, and the on-disk cache) on first use."""
    from smembed.embedding import _edit_kernels

    return _edit_kernels


def _norms(seqs: list[npt.NDArray[np.float64]]) -> tuple[np.ndarray, np.ndarray]:
    """Lengths of the vectors and of the steps between them (``x[-1] = 0``), concatenated."""
    flat = np.concatenate(seqs, axis=0)
    before = np.zeros_like(flat)  # x[i - 1], with x[-1] = 0 at each sequence's start
    before[1:] = flat[:-1]
    before[np.cumsum([0, *(s.shape[0] for s in seqs[:-1])])] = 0.0
    return np.linalg.norm(flat, axis=1), np.linalg.norm(flat - before, axis=1)


def _one(kind: int, a: npt.ArrayLike, b: npt.ArrayLike, p1: float, p2: float) -> float:
    x, y = as_sequences([a, b])
    (lx, ly), (sx, sy) = ([np.linalg.norm(v, axis=1) for v in (x, y)],
                          [_norms([v])[1] for v in (x, y)])  # fmt: skip
    return float(_kernels()._pair(kind, x, y, lx, ly, sx, sy, p1, p2))


def _pairwise(
    kind: int, sequences: Sequence[npt.ArrayLike], p1: float, p2: float
) -> npt.NDArray[np.float64]:
    seqs = as_sequences(sequences)
    if kind in _NUMPY_KINDS and dtw.numpy_first(seqs):
        from smembed.embedding import _diagonal

        return _diagonal.pairwise(seqs, _NUMPY_KINDS[kind], penalty=p1)
    return _compiled_pairwise(kind, seqs, p1, p2)


def _compiled_pairwise(
    kind: int, seqs: list[npt.NDArray[np.float64]], p1: float, p2: float
) -> npt.NDArray[np.float64]:
    """:func:`_pairwise` through the compiled kernel."""
    offsets = np.zeros(len(seqs) + 1, dtype=np.int64)
    np.cumsum([s.shape[0] for s in seqs], out=offsets[1:])
    lengths, steps = _norms(seqs)
    out = np.zeros((len(seqs), len(seqs)))
    _kernels()._all_pairs(kind, np.concatenate(seqs, axis=0), lengths, steps, offsets, p1, p2, out)
    return out


def _check_nonnegative(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a float >= 0; got {value!r}.")
    if not np.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a float >= 0; got {value!r}.")
    return float(value)


def dtw_penalty(a: npt.ArrayLike, b: npt.ArrayLike, penalty: float = 1.0) -> float:
    """DTW with ``penalty`` added for every non-diagonal step (module docstring).

    Parameters
    ----------
    a : array-like of shape (len_a, d) or (len_a,)
    b : array-like of shape (len_b, d) or (len_b,)
    penalty : float, default=1.0
        Cost of each repeat (a step that advances one sequence only); 0 is the paper's DTW.

    Returns
    -------
    float

    Examples
    --------
    >>> dtw_penalty([1, 2, 3], [1, 2, 2, 3], penalty=0.5)
    0.5
    """
    return _one(_DTW, a, b, _check_nonnegative(penalty, "penalty"), 0.0)


def pairwise_dtw_penalty(
    sequences: Sequence[npt.ArrayLike], penalty: float = 1.0
) -> npt.NDArray[np.float64]:
    """:func:`dtw_penalty` between all pairs; ``distances`` of shape (n, n), symmetric."""
    return _pairwise(_DTW, sequences, _check_nonnegative(penalty, "penalty"), 0.0)


def erp(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
    """Edit distance with real penalty, gap 0 (module docstring).

    Examples
    --------
    >>> erp([[1, 0], [0, 1]], [[1, 0]])
    1.0
    """
    return _one(_ERP, a, b, 0.0, 0.0)


def pairwise_erp(sequences: Sequence[npt.ArrayLike]) -> npt.NDArray[np.float64]:
    """:func:`erp` between all pairs; ``distances`` of shape (n, n), symmetric."""
    return _pairwise(_ERP, sequences, 0.0, 0.0)


def twed(a: npt.ArrayLike, b: npt.ArrayLike, nu: float = 0.001, lam: float = 1.0) -> float:
    """Time-warp edit distance with time stamps 0, 1, 2, ... (module docstring).

    Parameters
    ----------
    a, b : array-like of shape (length, d) or (length,)
    nu : float, default=0.001
        Stiffness: cost per step of time shift between matched elements.
    lam : float, default=1.0
        Cost of a deletion on top of the step it deletes.
    """
    nu_, lam_ = _check_nonnegative(nu, "nu"), _check_nonnegative(lam, "lam")
    return _one(_TWED, a, b, nu_, lam_)


def pairwise_twed(
    sequences: Sequence[npt.ArrayLike], nu: float = 0.001, lam: float = 1.0
) -> npt.NDArray[np.float64]:
    """:func:`twed` between all pairs; ``distances`` of shape (n, n), symmetric."""
    nu_, lam_ = _check_nonnegative(nu, "nu"), _check_nonnegative(lam, "lam")
    return _pairwise(_TWED, sequences, nu_, lam_)


def cut_cycles(sequence: npt.ArrayLike, min_repeats: int = 2) -> npt.NDArray[np.float64]:
    """Keep a capped trajectory up to the end of its first full cycle.

    Finds the period ``p`` and the start ``t0`` of the longest periodic tail
    (``x[t] == x[t + p]`` for every ``t >= t0``) that repeats at least ``min_repeats`` times,
    choosing the one that keeps the fewest steps, ``t0 + p``; returns ``x[: t0 + p]``. A
    sequence without such a tail is returned whole. Apply it to the trajectories that did not
    reach the goal only: a straight run of a successful path is periodic too.

    Parameters
    ----------
    sequence : array-like of shape (length, d) or (length,)
    min_repeats : int, default=2
        How many times the cycle must be seen.

    Returns
    -------
    ndarray of shape (kept, d)

    Examples
    --------
    >>> cut_cycles([[0, 1], [1, 0], [0, -1], [0, 1], [0, -1], [0, 1], [0, -1]]).tolist()
    [[0.0, 1.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]]
    """
    (x,) = as_sequences([sequence])
    return x[: int(cycle_cut_lengths([x], min_repeats)[0])].copy()


def cycle_cut_lengths(
    sequences: Sequence[npt.ArrayLike], min_repeats: int = 2
) -> npt.NDArray[np.int64]:
    """How many steps :func:`cut_cycles` keeps of each sequence, in linear time.

    Reversed, the sequence ``r`` has a ``p``-periodic tail of ``x`` as a ``p``-periodic prefix,
    of length ``p + Z[p]``, where ``Z[p]`` is the Z-function of ``r`` (the longest common
    prefix of ``r`` and ``r[p:]``). So the tail starts at ``t0 = n - p - Z[p]``, the cut keeps
    ``t0 + p = n - Z[p]`` steps, and it repeats ``min_repeats`` times when
    ``Z[p] >= (min_repeats - 1) * p``. ``Z[p]`` of every sequence is computed for all ``p`` by
    vectorised comparisons (:func:`_cut_lengths`): quadratic work per sequence, but in numpy,
    where Gusfield's linear-time Z-function ran element by element in Python and cost most of
    the graded distance's time.

    Parameters
    ----------
    sequences : sequence of array-like, each of shape (length_i, d) or (length_i,)
    min_repeats : int, default=2

    Returns
    -------
    ndarray of int, shape (n,)
    """
    return _cut_lengths(as_sequences(sequences), min_repeats)


#: Sequences x steps compared at once by :func:`_cut_lengths` (bounds its memory).
CUT_BLOCK = 1 << 22


def _cut_lengths(seqs: list[npt.NDArray[np.float64]], min_repeats: int) -> npt.NDArray[np.int64]:
    """:func:`cycle_cut_lengths` of validated sequences: every period at once, in numpy.

    Each step becomes an integer code (equal vectors, equal codes; ``-0.0`` is ``0.0``), each
    sequence is reversed into a row padded with codes that match nothing, and for each period
    ``p`` one comparison of the rows with themselves shifted by ``p`` gives ``Z[p]`` of every
    row (its first mismatch). That is ``length`` array operations per block of similar lengths,
    where a Z-function in Python took one interpreted step per element (15 ms of a 16 ms
    graded distance at 99 capped GridWorld starts).
    """
    n = np.array([x.shape[0] for x in seqs], dtype=np.int64)
    if not seqs:
        return n
    flat = np.concatenate(seqs, axis=0) + 0.0  # -0.0 + 0.0 is 0.0: equal as Python compares
    codes = np.zeros(flat.shape[0], dtype=np.int64)
    for column in flat.T:  # one 1-D sort per dimension (np.unique(axis=0) sorts bytes, slowly)
        values, inverse = np.unique(column, return_inverse=True)
        codes = np.unique(codes * values.size + inverse, return_inverse=True)[1].reshape(-1)
    offsets = np.concatenate([[0], np.cumsum(n)])
    out = n.copy()
    order = np.argsort(n, kind="stable")  # similar lengths together: less padding
    step = max(1, CUT_BLOCK // int(n.max()))
    for lo in range(0, len(seqs), step):
        idx = order[lo : lo + step]
        lengths, width = n[idx], int(n[idx].max())
        rows = np.tile(-1 - np.arange(width), (idx.size, 1))  # padding: unequal to all
        for row, s_ in enumerate(idx):
            rows[row, : lengths[row]] = codes[offsets[s_] : offsets[s_ + 1]][::-1]
        best = lengths.copy()
        for p in range(1, width):
            eq = rows[:, : width - p] == rows[:, p:]
            z = np.where(eq.all(axis=1), width - p, eq.argmin(axis=1))
            ok = z >= (min_repeats - 1) * p  # z = 0 where p >= the length: padding
            best = np.where(ok, np.minimum(best, lengths - z), best)
        out[idx] = best
    return out
