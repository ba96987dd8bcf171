"""Landmark MDS (de Silva & Tenenbaum 2004) with out-of-sample embedding, for many trajectories.

Classical MDS needs all ``n (n - 1) / 2`` trajectory distances and an ``n x n`` matrix: at
100,000 starts that is out of reach. Landmark MDS (V. de Silva and J. B. Tenenbaum, "Sparse
multidimensional scaling using landmark points", Stanford technical report, 2004) needs only the
distances from every trajectory to ``L`` landmarks:

1. **Landmarks.** ``"maxmin"`` (default): the first is a seeded random trajectory; each next one
   is the trajectory farthest from the landmarks chosen so far (largest minimum distance), so the
   landmarks spread over the data; the distances to each new landmark are computed as it is
   chosen (:meth:`embedding.dtw.BlockedSequences.distances_to`, parallel over rows), so the
   selection costs exactly the ``n x L`` distances the embedding needs. ``"random"``: ``L``
   distinct trajectories uniformly at random (seeded). When every remaining trajectory is at
   distance 0 from a landmark (aliased starts), the rest are drawn at random.
2. **Landmark weights.** Each landmark stands for the points nearest to it (its Voronoi cell
   under the trajectory distance, read from the ``n x L`` distances; a point equidistant from
   several landmarks is shared equally): ``w_j`` is the cell's size, ``sum_j w_j = n``
   (``landmark_weights_``).
3. **Weighted classical MDS of the L x L landmark block.** With ``Delta`` the squared landmark
   distances, ``W = diag(w)`` and ``J_w = I - 1 w^T / n``, the block ``B_w = -1/2 J_w Delta J_w^T``
   is centred on the weighted landmark mean, and the ``k`` top eigenpairs of
   ``W^(1/2) B_w W^(1/2) = Z Lambda Z^T`` give ``V = W^(-1/2) Z`` and landmark coordinates
   ``E = V sqrt(lambda_k)`` (non-positive eigenvalues clipped, signs fixed as in
   :class:`embedding.mds.ClassicalMDS`).
4. **Triangulation** of every trajectory ``a`` (landmarks included) from its squared distances
   ``delta_a`` (shape (L,)) to the landmarks:
   ``x_a = -1/2 sum_j w_j (delta_aj - c_j) v_j / sqrt(lambda)``, ``c = Delta w / n``; a clipped
   component is 0. For a landmark this gives back its coordinates, and for Euclidean distances
   among points spanned by the landmarks it gives the exact coordinates (up to a rigid motion):
   the tests check both. :meth:`LandmarkMDS.transform` does the same for new trajectories, which
   is the *out-of-sample* embedding the paper leaves for future work.

With equal weights ``w_j = n / L`` steps 3-4 are de Silva & Tenenbaum's landmark MDS exactly
(``weighting="uniform"`` keeps it). The weights are the Nystrom quadrature of the full problem
(classical MDS of all ``n`` points is the eigenproblem ``B u = lambda u``; the landmarks sample
its sums, and a landmark that stands for many points must count as many): the density-weighted
Nystrom method of K. Zhang and J. T. Kwok (Neural Computation 21(1), 2009), who weight k-means
centres by their cluster sizes. With weights the spectrum approximates the full matrix's
eigenvalues themselves (unweighted, it is about ``L / n`` times them).

Why weights: measured, not assumed
----------------------------------
``scripts/landmark_diagnosis.py`` prints these figures. On a 50 x 50 open grid (goal in a
corner, 2,499 starts, fixed-order shortest-path policy) the full method's error is 0.386 and
unweighted landmark MDS at L = 200 gave 0.435; over 8 seeds of the landmark draw its error minus
the full one was +0.037 +- 0.059 (max 0.18) with max-min and +0.068 +- 0.076 with random
landmarks. Its embedding is close to the full one (Procrustes disparity 0.014 +- 0.022 between
them) but that world's error is set by about 100 starts on the two border lines (their sequences
are one move repeated, far from every other): the landmarks over-sample them (max-min picks
extremes), unweighted triangulation counts each landmark once, and the border arms move.
Triangulating with the full method's own landmark coordinates (an oracle) still gave +0.065
(max-min) and +0.12 (random), so the triangulation, not the landmark block, was the error.
Alternatives measured on the same matrix: pivot MDS (SVD of the centred ``n x L`` block) +0.34,
because the DTW matrix's negative eigenvalues (the most negative is -2.1e5 against lambda_2 =
1.5e5) enter as large singular values; an unweighted Nystrom re-orthogonalisation +0.15 +- 0.11;
stress majorisation (SMACOF) was not pursued, as it minimises a different objective from
classical MDS and cannot agree with it by design. The Voronoi weights gave +0.005 +- 0.016
(max-min) and +0.003 +- 0.005 (random) on that grid, and within 0.02 on the made-up worlds of
``smembed bench scale`` but one (where the unweighted method was off by up to 0.05-0.07;
``docs/scale.md`` has the run). One draw's error still varies with the draw (on the open grid,
weighted, L = 200: sd 0.018 over 12 draws, 3 of them off by more than 0.02), so
:func:`embedding.evaluate` draws three times by default (``n_draws``): each draw alone gives the
spread of the error it reports (``landmark_spread``), and the map uses the landmarks of all
three (551 distinct on that grid, for the distances the three draws cost anyway): off by at most
0.012 over the same 12 seeds.

Why this is written here: scikit-learn has classical (``ClassicalMDS``) and SMACOF MDS but no
landmark MDS, and scipy has no MDS at all; a search of PyPI's package names and summaries (for
"landmark", "lmds", "multidimensional scaling") found no maintained landmark-MDS package;
scikit-learn's ``Nystroem`` approximates a positive semi-definite kernel's feature map, with
neither weights nor the indefinite, double-centred matrix MDS needs. The method is short (a
landmark choice, cell counts, one small symmetric eigenproblem from scipy, one matrix product);
what matters is
that it never forms the ``n x n`` DTW matrix, which is why the landmark distances come from our
own DTW kernel.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg

from smembed._checks import OneOf, check
from smembed.embedding.distances import DEFAULT_DISTANCE
from smembed.embedding.dtw import BlockedSequences, as_sequences
from smembed.embedding.mds import (
    N_SPECTRUM,
    _flip_signs,
    check_distance_matrix,
    spectrum_summary,
)

__all__ = [
    "DEFAULT_DRAWS",
    "DEFAULT_N_LANDMARKS",
    "LANDMARK_ABOVE",
    "LANDMARK_DISTANCES",
    "LANDMARK_METHODS",
    "WEIGHTINGS",
    "LandmarkMDS",
    "landmark_weights",
    "select_landmarks",
    "triangulate",
]

#: Landmark choices (:func:`select_landmarks`).
LANDMARK_METHODS = ("maxmin", "random")
#: Landmark weightings (:func:`landmark_weights`): ``"voronoi"`` (cell sizes, the default) or
#: ``"uniform"`` (de Silva & Tenenbaum's landmark MDS).
WEIGHTINGS = ("voronoi", "uniform")
#: Default number of landmarks (capped at ``n``); see the module docstring for how it was chosen.
DEFAULT_N_LANDMARKS = 200
#: Landmark draws of :func:`embedding.evaluate` (``landmark_draws``); see the module docstring.
DEFAULT_DRAWS = 3
#: ``method="auto"`` of :func:`embedding.evaluate` uses landmark MDS for more starts than this:
#: above it the full matrix (``n**2 * 8`` bytes, 72 MB at 3,000) and its all-pairs DTW cost more
#: than the landmark method by a factor ``n / (2 L)`` >= 7.5 at the default ``L``.
LANDMARK_ABOVE = 3000


def _transform_for(distance: str) -> Callable[[npt.NDArray[np.float64]], npt.NDArray[np.float64]]:
    if distance == "dtw":
        return lambda s: s
    from smembed.embedding.distances import remaining_displacement

    return remaining_displacement


#: Trajectory distances that landmark MDS can compute against landmarks only (DTW of the motor
#: sequences, or of their remaining-displacement sequences).
LANDMARK_DISTANCES = ("dtw", "dtw-remaining")


def _cached(
    distances_to: Callable[[npt.NDArray[np.int64]], npt.NDArray[np.float64]],
) -> Callable[[npt.NDArray[np.int64]], npt.NDArray[np.float64]]:
    """``distances_to`` that computes each landmark's column once (draws share landmarks)."""
    columns: dict[int, npt.NDArray[np.float64]] = {}

    def cached(idx: npt.NDArray[np.int64]) -> npt.NDArray[np.float64]:
        new = np.array([i for i in dict.fromkeys(int(i) for i in idx) if i not in columns])
        if new.size:
            for i, column in zip(new, np.asarray(distances_to(new)).T, strict=True):
                columns[int(i)] = column
        return np.stack([columns[int(i)] for i in idx], axis=1)

    return cached


def _check_int(name: str, value: Any, low: int, high: int | None = None) -> int:
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok or value < low or (high is not None and value > high):
        span = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be an int {span}; got {value!r}.")
    return int(value)


def select_landmarks(
    distances_to: Callable[[npt.NDArray[np.int64]], npt.NDArray[np.float64]],
    n: int,
    n_landmarks: int,
    method: str = "maxmin",
    rng: np.random.Generator | None = None,
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
    """Choose ``n_landmarks`` of ``n`` points and return their distances to every point.

    Parameters
    ----------
    distances_to : callable
        ``distances_to(indices)`` returns the distances of every point to the points
        ``indices`` (int array), shape ``(n, len(indices))``.
    n : int
        Number of points.
    n_landmarks : int
        In ``[1, n]``.
    method : {"maxmin", "random"}
        See the module docstring.
    rng : numpy.random.Generator, optional
        Draws the first (``"maxmin"``) or all (``"random"``) landmarks.

    Returns
    -------
    indices : ndarray of int, shape (n_landmarks,)
        In the order chosen.
    to_landmarks : ndarray of shape (n, n_landmarks)
        Column ``j`` holds the distances to point ``indices[j]``.
    """
    check("landmark_method", method, OneOf(LANDMARK_METHODS))
    big_l = _check_int("n_landmarks", n_landmarks, 1, n)
    rng = np.random.default_rng() if rng is None else rng
    if method == "random":
        idx = np.sort(rng.choice(n, size=big_l, replace=False)).astype(np.int64)
        return idx, np.asarray(distances_to(idx), dtype=np.float64)
    idx = np.zeros(big_l, dtype=np.int64)
    out = np.zeros((n, big_l))
    nearest = np.full(n, np.inf)
    chosen = np.zeros(n, dtype=bool)
    idx[0] = rng.integers(n)
    for j in range(big_l):
        if j > 0:
            far = int(np.argmax(np.where(chosen, -np.inf, nearest)))
            if nearest[far] <= 0:  # every other point duplicates a landmark: fill at random
                rest = rng.permutation(np.flatnonzero(~chosen))[: big_l - j]
                idx[j:] = rest
                out[:, j:] = distances_to(rest)
                break
            idx[j] = far
        column = np.asarray(distances_to(idx[j : j + 1]), dtype=np.float64)[:, 0]
        out[:, j] = column
        chosen[idx[j]] = True
        np.minimum(nearest, column, out=nearest)
    return idx, out


def landmark_weights(to_landmarks: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """How many points each landmark stands for: the sizes of its Voronoi cell.

    Parameters
    ----------
    to_landmarks : array-like of shape (n, L)
        Distances from every point to every landmark.

    Returns
    -------
    ndarray of shape (L,)
        ``w_j``: the number of points whose nearest landmark is ``j``; a point at the same least
        distance from several landmarks adds ``1 / (their number)`` to each. Sums to ``n``.
    """
    d = np.asarray(to_landmarks, dtype=np.float64)
    nearest = d <= d.min(axis=1, keepdims=True)
    share = nearest / nearest.sum(axis=1, keepdims=True)
    weights: npt.NDArray[np.float64] = share.sum(axis=0)
    return weights


def triangulate(
    to_landmarks: npt.ArrayLike,
    landmark_points: npt.NDArray[np.float64],
    eigenvalues: npt.NDArray[np.float64],
    mean_squared: npt.NDArray[np.float64],
    weights: npt.NDArray[np.float64] | None = None,
) -> npt.NDArray[np.float64]:
    """Place points from their distances to the landmarks (module docstring, step 4).

    Parameters
    ----------
    to_landmarks : array-like of shape (m, L)
        Distances (not squared) from each point to each landmark.
    landmark_points : ndarray of shape (L, k)
        The landmarks' MDS coordinates ``V sqrt(lambda_k)``.
    eigenvalues : ndarray of shape (k,)
        ``lambda_k``; components with ``lambda <= 0`` are 0.
    mean_squared : ndarray of shape (L,)
        ``c``: the (weighted) mean over landmarks of the squared landmark distances.
    weights : ndarray of shape (L,), optional
        ``w``; None: equal weights with ``landmark_points`` orthogonal columns (de Silva &
        Tenenbaum's formula ``-1/2 (delta - c) @ (U / sqrt(lambda))``).

    Returns
    -------
    ndarray of shape (m, k)
    """
    d = np.asarray(to_landmarks, dtype=np.float64)
    positive = eigenvalues > 0
    pinv = np.zeros_like(landmark_points)
    pinv[:, positive] = landmark_points[:, positive] / eigenvalues[positive]
    if weights is not None:
        pinv *= weights[:, None]
    points: npt.NDArray[np.float64] = -0.5 * ((np.square(d) - mean_squared) @ pinv)
    return points


def _weighted_block_mds(
    block: npt.NDArray[np.float64], weights: npt.NDArray[np.float64], k: int, n_spectrum: int | None
) -> dict[str, Any]:
    """Weighted classical MDS of the landmark block (module docstring, step 3), dense ``eigh``.

    Returns the fitted attributes ``ClassicalMDS`` would have (``embedding_``, ``eigenvalues_``,
    ``spectrum_``, ``bottom_spectrum_``, ``weights_``, ``negative_share_``, ``n_clipped_``) and
    ``mean_squared_`` (``c``).
    """
    big_l = block.shape[0]
    n = float(weights.sum())
    sq = np.square(block)
    c = sq @ weights / n
    b = -0.5 * (sq - c[None, :] - c[:, None] + float(weights @ c) / n)
    root = np.sqrt(weights)
    values, vectors = scipy.linalg.eigh(root[:, None] * b * root[None, :])
    values, vectors = values[::-1], vectors[:, ::-1]
    m = min(max(k if n_spectrum is None else n_spectrum, k), big_l)
    top = values[:m].copy()
    bottom = np.sort(values[m:])[: min(m, big_l - m)] if n_spectrum is not None else np.zeros(0)
    z = _flip_signs(np.ascontiguousarray(vectors[:, :k]))
    eig = top[:k].copy()
    v = np.divide(z, root[:, None], out=np.zeros_like(z), where=root[:, None] > 0)
    weights_, negative_share = spectrum_summary(top, bottom if n_spectrum is not None else None)
    return {
        "embedding_": v * np.sqrt(np.maximum(eig, 0.0)),
        "eigenvalues_": eig,
        "spectrum_": top,
        "bottom_spectrum_": bottom,
        "weights_": weights_,
        "negative_share_": negative_share,
        "n_clipped_": int(np.sum(eig <= 0)),
        "mean_squared_": c,
    }


class LandmarkMDS:
    """Landmark MDS of trajectories (or of a distance matrix), with ``transform`` for new ones.

    The estimator contract of scikit-learn: ``__init__`` only stores, :meth:`fit` validates and
    returns ``self``, fitted attributes end in ``_``. See the module docstring for the method.

    Parameters
    ----------
    n_components : int, default=2
        Embedding dimension ``k``; at most ``n_landmarks - 1``.
    n_landmarks : int or None, default=None
        ``L``, in ``[n_components + 1, n]``. None: ``min(DEFAULT_N_LANDMARKS, n)``.
    landmark_method : {"maxmin", "random"}, default="maxmin"
        How the landmarks are chosen (:func:`select_landmarks`).
    distance : {"dtw", "dtw-remaining"}, default="dtw"
        The trajectory distance (as in :data:`embedding.distances.DISTANCES`); ignored by
        :meth:`fit_distances`.
    weighting : {"voronoi", "uniform"}, default="voronoi"
        Landmark weights (module docstring): cell sizes, or equal (de Silva & Tenenbaum).
    n_draws : int, default=1
        Landmark draws of ``L`` each: the first seeded by ``seed``, each further one by its own
        generator spawned from it. With more than one, every draw embeds every point alone
        (``draw_embeddings_``: the spread of a measurement over draws shows how much one draw
        can be trusted), and the fitted map uses the landmarks of all draws together (at most
        ``n_draws * L``; draws share landmarks, whose distances are computed once), so the
        draws' distances are not spent on the spread only.
    n_spectrum : int or None, default=10
        Eigenvalues of the landmark block kept for the scree (:class:`embedding.mds.ClassicalMDS`).
    seed : int, optional
        Seeds the landmark choice.

    Attributes
    ----------
    embedding_ : ndarray of shape (n, n_components)
        Every fitted point, triangulated.
    landmark_indices_ : ndarray of int, shape (L_all,)
        Which points are the landmarks, in the order chosen (every draw's, first occurrences;
        ``L_all = L`` for one draw).
    landmarks_ : list of ndarray
        The landmark sequences (after the distance's transform) that :meth:`transform` compares
        new trajectories with (empty after :meth:`fit_distances`).
    landmark_distances_ : ndarray of shape (n, L)
        Distances from every point to every landmark.
    landmark_points_ : ndarray of shape (L, n_components)
        The landmarks' classical-MDS coordinates.
    landmark_weights_ : ndarray of shape (L,)
        ``w`` (:func:`landmark_weights`; ``n / L`` each for ``weighting="uniform"``).
    draw_embeddings_ : list of ndarray of shape (n, n_components)
        One per draw, each from that draw's ``L`` landmarks alone (one draw: ``[embedding_]``).
    draw_landmarks_ : list of ndarray of int
        The landmarks of each draw; the first is ``landmark_indices_``.
    fit_times_ : dict of str to float
        ``"distances"``: seconds :meth:`fit` spent choosing landmarks and computing the
        ``n x L`` distances, every draw included (the rest is the landmark MDS and the
        triangulation).
    eigenvalues_, spectrum_, bottom_spectrum_, weights_, negative_share_, n_clipped_
        Those of the landmark block's :class:`embedding.mds.ClassicalMDS`.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> seqs = [rng.standard_normal((int(rng.integers(2, 9)), 2)) for _ in range(60)]
    >>> lmds = LandmarkMDS(n_components=2, n_landmarks=20, seed=0).fit(seqs[:50])
    >>> lmds.embedding_.shape, lmds.transform(seqs[50:]).shape
    ((50, 2), (10, 2))
    """

    def __init__(
        self,
        n_components: int = 2,
        *,
        n_landmarks: int | None = None,
        landmark_method: str = "maxmin",
        distance: str = DEFAULT_DISTANCE,
        n_spectrum: int | None = N_SPECTRUM,
        seed: int | None = None,
        weighting: str = "voronoi",
        n_draws: int = 1,
    ) -> None:
        self.n_components = n_components
        self.n_landmarks = n_landmarks
        self.landmark_method = landmark_method
        self.distance = distance
        self.n_spectrum = n_spectrum
        self.seed = seed
        self.weighting = weighting
        self.n_draws = n_draws

    def _check(self, n: int) -> int:
        """Validate the parameters for ``n`` points; return ``L``."""
        check("landmark_method", self.landmark_method, OneOf(LANDMARK_METHODS))
        if self.weighting not in WEIGHTINGS:
            raise ValueError(f"weighting must be one of {WEIGHTINGS}; got {self.weighting!r}.")
        _check_int("n_draws", self.n_draws, 1)
        k = _check_int("n_components", self.n_components, 1)
        if n < k + 1:
            raise ValueError(
                f"landmark MDS in n_components={k} dimensions needs at least {k + 1} points; "
                f"got {n}."
            )
        if self.n_landmarks is None:
            return max(min(DEFAULT_N_LANDMARKS, n), k + 1)
        return _check_int(
            f"n_landmarks (for {n} points, n_components={k})", self.n_landmarks, k + 1, n
        )

    def fit(self, sequences: Sequence[npt.ArrayLike], y: Any = None) -> LandmarkMDS:
        """Choose landmarks among ``sequences``, embed them, triangulate every sequence.

        Parameters
        ----------
        sequences : sequence of array-like, each of shape (length_i, d)
            Motor-vector sequences (:meth:`embedding.trajectories.Trajectories.sequences`).
        y : ignored

        Returns
        -------
        self
        """
        if self.distance not in LANDMARK_DISTANCES:
            raise ValueError(
                f"distance must be one of {LANDMARK_DISTANCES} for landmark MDS; "
                f"got {self.distance!r}."
            )
        t0 = time.perf_counter()
        seqs = as_sequences(sequences)
        big_l = self._check(len(seqs))
        transform = _transform_for(self.distance)
        rows = BlockedSequences([np.ascontiguousarray(transform(s)) for s in seqs])

        def distances_to(idx: npt.NDArray[np.int64]) -> npt.NDArray[np.float64]:
            return rows.distances_to([rows.sequences[i] for i in idx])

        cached = _cached(distances_to)
        draws = self._draws(cached, len(seqs), big_l)
        self.fit_times_ = {"distances": time.perf_counter() - t0}
        self._fit_draws(draws, cached)
        self.landmarks_ = [rows.sequences[i] for i in self.landmark_indices_]
        return self

    def fit_distances(self, distances: npt.ArrayLike, y: Any = None) -> LandmarkMDS:
        """Landmark MDS of a full distance matrix (columns are read only for the landmarks).

        Parameters
        ----------
        distances : array-like of shape (n, n)
            See :func:`embedding.mds.check_distance_matrix`.
        y : ignored

        Returns
        -------
        self
            :meth:`transform` then needs distances: :meth:`transform_distances`.
        """
        d = check_distance_matrix(distances)
        big_l = self._check(d.shape[0])
        draws = self._draws(lambda i: d[:, i], d.shape[0], big_l)
        self._fit_draws(draws, lambda i: d[:, i])
        self.landmarks_ = []
        return self

    def _draws(
        self,
        distances_to: Callable[[npt.NDArray[np.int64]], npt.NDArray[np.float64]],
        n: int,
        big_l: int,
    ) -> list[tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]]:
        """Every draw's landmarks and ``n x L`` distances; the first seeded as before draws."""
        rng = np.random.default_rng(self.seed)
        first = select_landmarks(distances_to, n, big_l, self.landmark_method, rng)
        more = rng.spawn(self.n_draws - 1) if self.n_draws > 1 else []
        rest = [select_landmarks(distances_to, n, big_l, self.landmark_method, g) for g in more]
        return [first, *rest]

    def _fit_draws(
        self,
        draws: list[tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]],
        distances_to: Callable[[npt.NDArray[np.int64]], npt.NDArray[np.float64]],
    ) -> LandmarkMDS:
        """Embed with each draw alone (when there are several), then with all their landmarks."""
        embeddings = []
        if len(draws) > 1:
            for idx, to_landmarks in draws:
                embeddings.append(self._fit_landmarks(idx, to_landmarks).embedding_)
        pooled = np.array(
            list(dict.fromkeys(int(i) for idx, _ in draws for i in idx)), dtype=np.int64
        )
        columns = draws[0][1] if len(draws) == 1 else distances_to(pooled)
        self._fit_landmarks(pooled, columns)
        self.draw_embeddings_ = embeddings or [self.embedding_]
        self.draw_landmarks_ = [idx for idx, _ in draws]
        return self

    def _fit_landmarks(
        self, idx: npt.NDArray[np.int64], to_landmarks: npt.NDArray[np.float64]
    ) -> LandmarkMDS:
        block = to_landmarks[idx]
        block = (block + block.T) / 2.0  # DTW is symmetric; rounding-level asymmetry only
        np.fill_diagonal(block, 0.0)
        if self.weighting == "uniform":
            weights = np.full(len(idx), to_landmarks.shape[0] / len(idx))
        else:
            weights = landmark_weights(to_landmarks)
        fitted = _weighted_block_mds(block, weights, self.n_components, self.n_spectrum)
        self.landmark_indices_ = idx
        self.landmark_distances_ = to_landmarks
        self.landmark_weights_ = weights
        self.landmark_points_ = fitted["embedding_"]
        self.eigenvalues_ = fitted["eigenvalues_"]
        self.spectrum_ = fitted["spectrum_"]
        self.bottom_spectrum_ = fitted["bottom_spectrum_"]
        self.weights_ = fitted["weights_"]
        self.negative_share_ = fitted["negative_share_"]
        self.n_clipped_ = fitted["n_clipped_"]
        self.mean_squared_ = fitted["mean_squared_"]
        self.embedding_ = self.transform_distances(to_landmarks)
        return self

    def transform_distances(self, to_landmarks: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Embed points given their distances to the landmarks.

        Parameters
        ----------
        to_landmarks : array-like of shape (m, L)
            Column ``j``: distance to landmark ``landmark_indices_[j]``.

        Returns
        -------
        ndarray of shape (m, n_components)
        """
        self._check_fitted()
        d = np.asarray(to_landmarks, dtype=np.float64)
        big_l = len(self.landmark_indices_)
        if d.ndim != 2 or d.shape[1] != big_l or not np.all(np.isfinite(d)) or np.any(d < 0):
            raise ValueError(
                f"to_landmarks must be finite non-negative distances of shape (m, {big_l}); "
                f"got shape {d.shape}."
            )
        return triangulate(
            d, self.landmark_points_, self.eigenvalues_, self.mean_squared_, self.landmark_weights_
        )

    def transform(self, sequences: Sequence[npt.ArrayLike]) -> npt.NDArray[np.float64]:
        """Embed new trajectories into the fitted map (out of sample).

        Only their distances to the ``L`` landmarks are computed; the map does not change.

        Parameters
        ----------
        sequences : sequence of array-like, each of shape (length_i, d)
            Same ``d`` as the fitted sequences.

        Returns
        -------
        ndarray of shape (m, n_components)
        """
        self._check_fitted()
        if not self.landmarks_:
            raise ValueError(
                "this LandmarkMDS was fitted on a distance matrix (fit_distances); use "
                "transform_distances with the distances to its landmarks."
            )
        seqs = as_sequences(sequences)
        d = self.landmarks_[0].shape[1]
        if seqs[0].shape[1] != d:
            raise ValueError(
                f"sequences must have the fitted vector dimension d = {d}; got d = "
                f"{seqs[0].shape[1]}."
            )
        transform = _transform_for(self.distance)
        rows = BlockedSequences([np.ascontiguousarray(transform(s)) for s in seqs])
        return self.transform_distances(rows.distances_to(self.landmarks_))

    def fit_transform(
        self, sequences: Sequence[npt.ArrayLike], y: Any = None
    ) -> npt.NDArray[np.float64]:
        """Fit and return ``embedding_`` of shape (n, n_components)."""
        return self.fit(sequences).embedding_

    def _check_fitted(self) -> None:
        if not hasattr(self, "landmark_points_"):
            raise ValueError("this LandmarkMDS is not fitted yet; call fit first.")
