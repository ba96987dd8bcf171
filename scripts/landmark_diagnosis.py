"""Why unweighted landmark MDS missed the full method on a 50 x 50 open grid (issue 21, item 1).

Prints the figures quoted in ``embedding/landmark.py``'s docstring ("Why weights: measured, not
assumed"). The world: an open 50 x 50 GridWorld, goal in the top-left corner, every free cell a
start (2,499), the fixed-order shortest-path policy (``bench scale``'s ``ShortestPathPolicy``).
All landmark variants read the columns of the one full DTW matrix, so they differ only in the
method. Run (about a minute and a half of CPU; a heavy command)::

    flock /tmp/heavy_b.lock .venv/bin/python scripts/landmark_diagnosis.py

Pivot MDS and the unweighted Nystrom re-orthogonalisation are written out here because they
are alternatives measured once, not library code: scikit-learn has neither for an indefinite,
double-centred matrix.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.benchmarks.bench.scale import ShortestPathPolicy, open_layout
from smembed.embedding import procrustes, rollout
from smembed.embedding.dtw import pairwise_dtw
from smembed.embedding.landmark import LandmarkMDS
from smembed.embedding.mds import ClassicalMDS

Array = npt.NDArray[np.float64]


def error(poses: Array, points: Array) -> float:
    """Procrustes error, 1.0 for a degenerate embedding."""
    try:
        return float(procrustes(poses, points).error)
    except ValueError:
        return 1.0


def pivot_mds(d: Array, idx: npt.NDArray[np.int64], k: int = 2) -> Array:
    """Brandes & Pich's pivot MDS: SVD of the double-centred n x L squared distances."""
    c = np.square(d[:, idx])
    c = -0.5 * (c - c.mean(axis=0) - c.mean(axis=1, keepdims=True) + c.mean())
    u, s, _ = np.linalg.svd(c, full_matrices=False)
    return u[:, :k] * np.sqrt(s[:k])


def nystrom(d: Array, idx: npt.NDArray[np.int64], k: int = 2) -> Array:
    """Unweighted Nystrom approximation of B = C W^+ C^T, its top eigenvectors (one-shot QR)."""
    c = np.square(d[:, idx])
    c = -0.5 * (c - c.mean(axis=0) - c.mean(axis=1, keepdims=True) + c.mean())
    w = (c[idx] + c[idx].T) / 2
    lam, u = np.linalg.eigh(w)
    keep = np.abs(lam) > 1e-9 * np.abs(lam).max()
    g = c @ u[:, keep] / np.sqrt(np.abs(lam[keep]))
    q, r = np.linalg.qr(g)
    mu, v = np.linalg.eigh((r * np.sign(lam[keep])) @ r.T)
    top = np.argsort(mu)[::-1][:k]
    return (q @ v[:, top]) * np.sqrt(np.maximum(mu[top], 0))


def oracle_triangulation(d: Array, idx: npt.NDArray[np.int64], full: Array) -> Array:
    """Least-squares triangulation from the full method's own landmark coordinates."""
    y = full[idx]
    d2 = np.square(d[:, idx])
    yy = np.sum(y * y, axis=1)
    rhs = (d2 - d2.mean(axis=1, keepdims=True)) - (yy - yy.mean())
    return np.linalg.lstsq(-2 * (y - y.mean(axis=0)), rhs.T, rcond=None)[0].T


def stats(gaps: list[float]) -> str:
    """Mean, sd, largest absolute value and count above 0.02."""
    g = np.asarray(gaps)
    over = int(np.sum(np.abs(g) > 0.02))
    return (
        f"{g.mean():+.3f} +- {g.std():.3f} (max abs {np.abs(g).max():.3f}, "
        f"{over}/{g.size} off by more than 0.02)"
    )


def main() -> None:
    """Print each variant's error minus the full method's, over seeds of the landmark draw."""
    side = 50
    env = gym.make("GridWorld-v0", layout=open_layout(side), max_episode_steps=2 * side)
    trajs = rollout(ShortestPathPolicy(env), env, env.unwrapped.evaluation_starts(), seed=0)
    poses = trajs.starts
    d = pairwise_dtw(trajs.sequences())
    full = ClassicalMDS(2).fit(d)
    e_full = error(poses, full.embedding_)
    print(f"open {side} x {side}, {len(d)} starts; full method error {e_full:.4f}")
    top, bottom = np.round(full.spectrum_[:3]), np.round(full.bottom_spectrum_[:2])
    print(f"full spectrum: top {top}, bottom {bottom}")
    for method in ("maxmin", "random"):
        rows: dict[str, list[float]] = {}
        for seed in range(8):
            old = LandmarkMDS(2, n_landmarks=200, landmark_method=method, seed=seed,
                              weighting="uniform").fit_distances(d)  # fmt: skip
            idx = old.landmark_indices_
            new = LandmarkMDS(2, n_landmarks=200, landmark_method=method, seed=seed)
            new.fit_distances(d)
            for name, points in (
                ("unweighted (de Silva & Tenenbaum)", old.embedding_),
                ("oracle landmark coordinates, unweighted triangulation",
                 oracle_triangulation(d, idx, full.embedding_)),
                ("pivot MDS", pivot_mds(d, idx)),
                ("unweighted Nystrom, re-orthogonalised", nystrom(d, idx)),
                ("Voronoi-weighted, one draw", new.embedding_),
            ):  # fmt: skip
                rows.setdefault(name, []).append(error(poses, points) - e_full)
            rows.setdefault("disparity unweighted vs full embedding", []).append(
                error(full.embedding_, old.embedding_)
            )
        print(f"\nL = 200, {method} landmarks, 8 seeds: error minus the full method's")
        for name, gaps in rows.items():
            print(f"  {name}: {stats(gaps)}")
    one, pooled, sizes = [], [], []
    for seed in range(12):
        lm = LandmarkMDS(2, n_landmarks=200, seed=seed, n_draws=3).fit_distances(d)
        one.append(error(poses, lm.draw_embeddings_[0]) - e_full)
        pooled.append(error(poses, lm.embedding_) - e_full)
        sizes.append(len(lm.landmark_indices_))
    print("\nL = 200 max-min, Voronoi-weighted, 12 seeds")
    print(f"  one draw: {stats(one)}")
    print(f"  three draws pooled ({np.mean(sizes):.0f} landmarks on average): {stats(pooled)}")


if __name__ == "__main__":
    main()
