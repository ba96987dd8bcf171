"""``smembed bench dtw``: all-pairs DTW against dtaidistance, in the same run.

Data: ``n`` random 2-D sequences (standard normal entries) with lengths uniform in
``[min_len, max_len]``, drawn from one seeded generator. Ours is
:func:`embedding.dtw.pairwise_dtw`; the peer is dtaidistance's
``dtw_ndim.distance_matrix_fast(seqs, inner_dist="euclidean")`` (C, OpenMP), which computes the
same distance (Euclidean local cost, no final square root). Each repeat times ours then the peer,
after one warm-up call of each; the median of each is reported, with the ratio
(peer time / our time), cells/s (the sum over pairs ``i < j`` of ``len_i * len_j``, divided by
the time) and the largest relative difference between the two matrices. The CPU-time ratio
(process CPU time, all threads) does not depend on how much of the machine other processes take,
nor on how well each side balances its threads: it is the per-core efficiency. The first call of
``pairwise_dtw`` in the process is timed separately, beside a second call on the same input: it
compiles the numba kernels or loads them from numba's on-disk cache (the line says which), and
pays numba's own start-up.
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.benchmarks.common.tables import markdown_table


@dataclass
class Config:
    """Settings of the DTW benchmark."""

    #: numbers of sequences to time
    n: list[int] = field(default_factory=lambda: [500, 2000])
    #: shortest and longest sequence (inclusive)
    min_len: int = 10
    max_len: int = 40
    #: timed repeats per size (the median is reported), after one warm-up
    repeats: int = 3
    #: seed of the generator that draws the sequences
    seed: int = 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    d = Config()
    parser.add_argument("--n", type=int, nargs="+", default=d.n, help="numbers of sequences")
    parser.add_argument("--min-len", type=int, default=d.min_len, help="shortest sequence")
    parser.add_argument("--max-len", type=int, default=d.max_len, help="longest sequence")
    parser.add_argument("--repeats", type=int, default=d.repeats, help="timed repeats (median)")
    parser.add_argument("--seed", type=int, default=d.seed, help="seed of the data")


def make_sequences(
    n: int, min_len: int, max_len: int, rng: np.random.Generator
) -> list[npt.NDArray[np.float64]]:
    """``n`` random 2-D sequences with lengths uniform in ``[min_len, max_len]``."""
    lengths = rng.integers(min_len, max_len + 1, size=n)
    return [rng.standard_normal((int(m), 2)) for m in lengths]


def _peer() -> Any:
    try:
        from dtaidistance import dtw_ndim
    except ImportError:
        return None
    return dtw_ndim


def main(config: Config) -> dict[str, Any]:
    """Time ours and the peer for every ``config.n``; return the first-call time and the rows.

    Returns
    -------
    dict
        ``first_call_s`` and ``second_call_s`` (the same 96 sequences of 40 steps twice),
        ``cache`` (``"hit"``/``"miss"``), ``peer`` (bool) and ``rows``: one
        dict per size with ``n``, ``cells``, ``ours_s``, ``peer_s``, ``ratio``, ``cpu_ratio``,
        ``max_rel_diff`` (the last four are ``None`` without the peer).
    """
    from smembed.embedding import dtw as dtw_module

    if config.repeats < 1 or min(config.n) < 2 or not 1 <= config.min_len <= config.max_len:
        raise ValueError(
            "repeats must be >= 1, every n >= 2 and 1 <= min_len <= max_len; got "
            f"repeats={config.repeats}, n={config.n}, min_len={config.min_len}, "
            f"max_len={config.max_len}."
        )
    rng = np.random.default_rng(config.seed)
    # Enough work to take the parallel path (see SERIAL_BELOW), little enough to be quick.
    warm = make_sequences(96, 40, 40, rng)
    t0 = time.perf_counter()
    dtw_module.pairwise_dtw(warm)
    first_call = time.perf_counter() - t0
    t0 = time.perf_counter()
    dtw_module.pairwise_dtw(warm)
    second_call = time.perf_counter() - t0
    hits = dtw_module._kernels()._run_tasks_parallel.stats.cache_hits
    cache = "hit" if sum(hits.values()) > 0 else "miss"
    peer = _peer()
    rows = []
    for n in config.n:
        seqs = make_sequences(n, config.min_len, config.max_len, rng)
        lengths = np.array([len(s) for s in seqs], dtype=np.float64)
        cells = float((lengths.sum() ** 2 - (lengths**2).sum()) / 2)
        ours = dtw_module.pairwise_dtw(seqs)  # warm-up
        theirs = None if peer is None else peer.distance_matrix_fast(seqs, inner_dist="euclidean")
        t_ours, t_peer, cpu_ours, cpu_peer = [], [], [], []
        for _ in range(config.repeats):
            t, c = time.perf_counter(), time.process_time()
            dtw_module.pairwise_dtw(seqs)
            t_ours.append(time.perf_counter() - t)
            cpu_ours.append(time.process_time() - c)
            if peer is not None:
                t, c = time.perf_counter(), time.process_time()
                peer.distance_matrix_fast(seqs, inner_dist="euclidean")
                t_peer.append(time.perf_counter() - t)
                cpu_peer.append(time.process_time() - c)
        row: dict[str, Any] = {"n": n, "cells": cells, "ours_s": statistics.median(t_ours)}
        if theirs is not None:
            row["peer_s"] = statistics.median(t_peer)
            row["ratio"] = row["peer_s"] / row["ours_s"]
            row["cpu_ratio"] = statistics.median(cpu_peer) / statistics.median(cpu_ours)
            scale = np.maximum(np.abs(theirs), np.finfo(np.float64).tiny)
            row["max_rel_diff"] = float(np.max(np.abs(ours - theirs) / scale))
        else:
            row.update(peer_s=None, ratio=None, cpu_ratio=None, max_rel_diff=None)
        rows.append(row)
    return {
        "first_call_s": first_call,
        "second_call_s": second_call,
        "cache": cache,
        "peer": peer is not None,
        "rows": rows,
    }


def run(args: argparse.Namespace) -> int:
    """Run :func:`main` on the flags and print the table."""
    import numba

    from smembed.benchmarks.common.errors import UsageError

    config = Config(
        n=args.n, min_len=args.min_len, max_len=args.max_len, repeats=args.repeats, seed=args.seed
    )
    try:
        result = main(config)
    except ValueError as e:
        raise UsageError(str(e)) from e
    how = "loaded from" if result["cache"] == "hit" else "compiled into"
    print(
        f"first call of pairwise_dtw in this process: {result['first_call_s']:.3f} s, second "
        f"{result['second_call_s']:.3f} s (96 x 40 steps; numba cache {result['cache']}: "
        f"kernels {how} the on-disk cache)"
    )
    if not result["peer"]:
        print(
            "dtaidistance is not installed, so there is no peer to compare with: it is in the "
            "test extra (pip install -e '.[test]', or pip install dtaidistance)."
        )
    print(
        f"{config.min_len}..{config.max_len} steps of 2-D vectors, {numba.get_num_threads()} "
        f"threads, median of {config.repeats}; dtaidistance = dtw_ndim.distance_matrix_fast("
        'inner_dist="euclidean")'
    )
    header = ["N", "ours s", "ours Gcells/s", "dtaidistance s", "dtaidistance Gcells/s"]
    header += ["ratio", "CPU-time ratio", "max rel diff"]
    table = []
    for r in result["rows"]:
        cells = [str(r["n"]), f"{r['ours_s']:.3f}", f"{r['cells'] / r['ours_s'] / 1e9:.3f}"]
        if r["peer_s"] is None:
            cells += ["-", "-", "-", "-", "-"]
        else:
            cells += [
                f"{r['peer_s']:.3f}",
                f"{r['cells'] / r['peer_s'] / 1e9:.3f}",
                f"{r['ratio']:.2f}",
                f"{r['cpu_ratio']:.2f}",
                f"{r['max_rel_diff']:.1e}",
            ]
        table.append(cells)
    print(markdown_table(header, table, align=True))
    return 0
