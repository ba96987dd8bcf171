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

Each time is the median of ``--repeats`` runs after a warm-up; the ratio is peer / ours. The last
column is the largest difference between our embedding and the peer's (same sign convention).
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    parser.add_argument(
        "--n", type=int, nargs="+", default=[500, 2000], help="numbers of points (default 500 2000)"
    )
    parser.add_argument("--k", type=int, default=2, help="embedding dimension (default 2)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats (the median is reported)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random points")


def run(args: argparse.Namespace) -> int:
    """Time both on every ``n``; print a table with the ratios."""
    from functools import partial

    import numpy as np
    from scipy.spatial.distance import pdist, squareform
    from sklearn.manifold import ClassicalMDS as PeerMDS

    from benchmarks.timing import format_table, median_time
    from embedding.mds import ClassicalMDS, classical_mds

    if args.repeats < 1 or args.k < 1 or min(args.n) <= max(args.k, 21):
        raise SystemExit(
            f"--repeats and --k must be >= 1 and every --n > max(k, 21); got {args.repeats}, "
            f"{args.k}, {args.n}."
        )
    rng = np.random.default_rng(args.seed)
    rows = []
    for n in args.n:
        d = squareform(pdist(rng.uniform(0, 10, size=(n, 2)), "cityblock"))
        peer = PeerMDS(n_components=args.k, metric="precomputed")
        t_peer = median_time(partial(peer.fit, d), repeats=args.repeats)
        t_top = median_time(partial(classical_mds, d, args.k), repeats=args.repeats)
        ours = ClassicalMDS(args.k)
        t_scree = median_time(partial(ours.fit, d), repeats=args.repeats)
        diff = float(np.max(np.abs(ours.embedding_ - peer.embedding_)))
        rows.append(
            [
                f"{n:,}",
                f"{t_peer:.3f}",
                f"{t_top:.4f}",
                f"{t_peer / t_top:.1f}",
                f"{t_scree:.4f}",
                f"{t_peer / t_scree:.1f}",
                f"{diff:.1e}",
            ]
        )
    print(
        f"classical MDS, k = {args.k}, city-block distances of random points, median of "
        f"{args.repeats}"
    )
    header = [
        "n",
        "sklearn ClassicalMDS (s)",
        "ours top-k (s)",
        "ratio",
        "ours + scree (s)",
        "ratio",
        "max |ours - sklearn|",
    ]
    print(format_table(header, rows))
    return 0
