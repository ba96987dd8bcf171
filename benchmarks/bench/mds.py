"""``smembed bench mds``: classical MDS against scikit-learn's ``ClassicalMDS``, in the same run.

The data is what trajectory distances look like to MDS: a non-Euclidean distance matrix (the
city-block distances between ``n`` random points in the plane, whose double-centred matrix has
large negative eigenvalues, as DTW's has). Both sides get the same precomputed matrix:

- peer: ``sklearn.manifold.ClassicalMDS(n_components=k, metric="precomputed").fit`` (a full
  ``eigh``);
- ours, ``top-k``: :func:`embedding.classical_mds` (the ``k`` top eigenpairs only);
- ours, ``+ scree``: :class:`embedding.ClassicalMDS` as :func:`embedding.evaluate` runs it (the
  ``k`` top eigenpairs plus the 10 largest and 10 most negative eigenvalues, for the scree
  weights and the negative share).

Each time is the median of ``--repeats`` runs after a warm-up, the three interleaved round by
round (so that load from other processes falls on all alike); the ratio is peer / ours in wall
time, the CPU ratio the same in process CPU time (all threads: the work done, which waiting for
a core on a shared machine does not inflate). The last
column is the largest difference between our embedding and the peer's (same sign convention).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

from smembed.benchmarks.common.tables import markdown_table


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    parser.add_argument(
        "--n", type=int, nargs="+", default=[500, 2000], help="numbers of points (default 500 2000)"
    )
    parser.add_argument("--k", type=int, default=2, help="embedding dimension (default 2)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats (the median is reported)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random points")


def _interleaved(fns: list[Callable[[], object]], repeats: int) -> list[tuple[float, float]]:
    """Median (wall, CPU) seconds of each function; one run of each per round, after a warm-up.

    Interleaving puts load from other processes on a shared machine on all functions alike; the
    process CPU time (all threads) is the work done, which waiting for a core does not inflate.
    """
    for fn in fns:
        fn()
    wall: list[list[float]] = [[] for _ in fns]
    cpu: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            w0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall[i].append(time.perf_counter() - w0)
            cpu[i].append(time.process_time() - c0)
    return [(statistics.median(w), statistics.median(c)) for w, c in zip(wall, cpu, strict=True)]


def run(args: argparse.Namespace) -> int:
    """Time both on every ``n``; print a table with the ratios."""
    from functools import partial

    from scipy.spatial.distance import pdist, squareform
    from sklearn.manifold import ClassicalMDS as PeerMDS

    from smembed.benchmarks.common.errors import UsageError
    from smembed.embedding.mds import ClassicalMDS, classical_mds

    if args.repeats < 1 or args.k < 1 or min(args.n) <= max(args.k, 21):
        raise UsageError(
            f"--repeats and --k must be >= 1 and every --n > max(k, 21); got {args.repeats}, "
            f"{args.k}, {args.n}."
        )
    rng = np.random.default_rng(args.seed)
    rows = []
    for n in args.n:
        d = squareform(pdist(rng.uniform(0, 10, size=(n, 2)), "cityblock"))
        peer = PeerMDS(n_components=args.k, metric="precomputed")
        ours = ClassicalMDS(args.k)
        (p_w, p_c), (t_w, t_c), (s_w, s_c) = _interleaved(
            [partial(peer.fit, d), partial(classical_mds, d, args.k), partial(ours.fit, d)],
            args.repeats,
        )
        diff = float(np.max(np.abs(ours.embedding_ - peer.embedding_)))
        rows.append(
            [
                f"{n:,}",
                f"{p_w:.3f}",
                f"{t_w:.4f}",
                f"{p_w / t_w:.1f}",
                f"{p_c / t_c:.1f}",
                f"{s_w:.4f}",
                f"{p_w / s_w:.1f}",
                f"{p_c / s_c:.1f}",
                f"{diff:.1e}",
            ]
        )
    print(
        f"classical MDS, k = {args.k}, city-block distances of random points, median of "
        f"{args.repeats} interleaved rounds; ratio = sklearn / ours in wall time, CPU ratio in "
        "process CPU time"
    )
    header = [
        "n",
        "sklearn ClassicalMDS s",
        "ours top-k s",
        "ratio",
        "CPU ratio",
        "ours + scree s",
        "ratio",
        "CPU ratio",
        "max |ours - sklearn|",
    ]
    print(markdown_table(header, rows, align=True))
    return 0
