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
2. **Classical MDS of the L x L landmark block** (:class:`embedding.mds.ClassicalMDS`: the same
   clipping of non-positive eigenvalues and sign convention): landmark coordinates
   ``E = U_k sqrt(lambda_k)``.
3. **Triangulation** of every trajectory ``a`` (landmarks included) from its squared distances
   ``delta_a`` (shape (L,)) to the landmarks:
   ``x_a = -1/2 (delta_a - delta_mu) @ (U_k / sqrt(lambda_k))``, where ``delta_mu`` is the mean
   over landmarks of the landmark block's squared columns; a clipped component is 0. For a landmark
   this gives back its MDS coordinates (``U_k`` is orthogonal to the constant vector), and for
   Euclidean distances among points spanned by the landmarks it gives the exact coordinates (up to
   a rigid motion): the tests check both. :meth:`LandmarkMDS.transform` does the same for new
   trajectories, which is the *out-of-sample* embedding the paper leaves for future work.

The spectrum (``spectrum_``, ``weights_``, ``negative_share_``, the scree plot) is the landmark
block's. Its eigenvalues are about ``L / n`` times those of the full matrix; the normalised
weights compare directly.

Accuracy against ``L``
----------------------
Cost is ``n * L`` DTW evaluations instead of ``n**2 / 2``; memory ``n * L``. On Euclidean
distances any ``L > k`` landmarks in general position are exact. DTW matrices are not Euclidean,
and the triangulated points then depend on which landmarks were chosen: too few (``L`` near
``k``) and the map is distorted by the landmarks' own non-Euclidean error. ``smembed bench scale``
measures the Procrustes error of landmark MDS beside the full method on the same starts (RovingEye
with the gradient policy, n = 2,000) for several ``L`` and marks those within 0.02 of the full
method; :data:`DEFAULT_N_LANDMARKS` = 200 is where that criterion is to hold (``docs/scale.md``).

Why this is written here: scikit-learn has classical (``ClassicalMDS``) and SMACOF MDS but no
landmark MDS, and scipy has no MDS at all; a search of PyPI's package names and summaries (for
"landmark", "lmds", "multidimensional scaling") found no maintained landmark-MDS package. The
method is short (a landmark choice, one small eigenproblem, one matrix product); what matters is
that it never forms the ``n x n`` DTW matrix, which is why the landmark distances come from our
own DTW kernel.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.embedding.dtw import BlockedSequences, as_sequences
from smembed.embedding.mds import N_SPECTRUM, ClassicalMDS, check_distance_matrix

__all__ = [
    "DEFAULT_N_LANDMARKS",
    "LANDMARK_ABOVE",
    "LANDMARK_DISTANCES",
    "LANDMARK_METHODS",
    "LandmarkMDS",
    "select_landmarks",
    "triangulate",
]

#: Landmark choices (:func:`select_landmarks`).
LANDMARK_METHODS = ("maxmin", "random")
#: Default number of landmarks (capped at ``n``); see the module docstring for how it was chosen.
DEFAULT_N_LANDMARKS = 200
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
    if method not in LANDMARK_METHODS:
        raise ValueError(f"landmark_method must be one of {LANDMARK_METHODS}; got {method!r}.")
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


def triangulate(
    to_landmarks: npt.ArrayLike,
    landmark_points: npt.NDArray[np.float64],
    eigenvalues: npt.NDArray[np.float64],
    mean_squared: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]:
    """Place points from their distances to the landmarks (de Silva & Tenenbaum's formula).

    Parameters
    ----------
    to_landmarks : array-like of shape (m, L)
        Distances (not squared) from each point to each landmark.
    landmark_points : ndarray of shape (L, k)
        The landmarks' MDS coordinates ``U_k sqrt(lambda_k)``.
    eigenvalues : ndarray of shape (k,)
        ``lambda_k``; components with ``lambda <= 0`` are 0.
    mean_squared : ndarray of shape (L,)
        Mean over landmarks of the squared landmark distances (``delta_mu``).

    Returns
    -------
    ndarray of shape (m, k)
    """
    d = np.asarray(to_landmarks, dtype=np.float64)
    positive = eigenvalues > 0
    pinv = np.zeros_like(landmark_points)
    pinv[:, positive] = landmark_points[:, positive] / eigenvalues[positive]
    points: npt.NDArray[np.float64] = -0.5 * ((np.square(d) - mean_squared) @ pinv)
    return points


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
    n_spectrum : int or None, default=10
        Eigenvalues of the landmark block kept for the scree (:class:`embedding.mds.ClassicalMDS`).
    seed : int, optional
        Seeds the landmark choice.

    Attributes
    ----------
    embedding_ : ndarray of shape (n, n_components)
        Every fitted point, triangulated.
    landmark_indices_ : ndarray of int, shape (L,)
        Which points are the landmarks, in the order chosen.
    landmarks_ : list of ndarray
        The landmark sequences (after the distance's transform) that :meth:`transform` compares
        new trajectories with (empty after :meth:`fit_distances`).
    landmark_distances_ : ndarray of shape (n, L)
        Distances from every point to every landmark.
    landmark_points_ : ndarray of shape (L, n_components)
        The landmarks' classical-MDS coordinates.
    fit_times_ : dict of str to float
        ``"distances"``: seconds :meth:`fit` spent choosing landmarks and computing the
        ``n x L`` distances (the rest is the landmark MDS and the triangulation).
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
        distance: str = "dtw",
        n_spectrum: int | None = N_SPECTRUM,
        seed: int | None = None,
    ) -> None:
        self.n_components = n_components
        self.n_landmarks = n_landmarks
        self.landmark_method = landmark_method
        self.distance = distance
        self.n_spectrum = n_spectrum
        self.seed = seed

    def _check(self, n: int) -> int:
        """Validate the parameters for ``n`` points; return ``L``."""
        if self.landmark_method not in LANDMARK_METHODS:
            raise ValueError(
                f"landmark_method must be one of {LANDMARK_METHODS}; got {self.landmark_method!r}."
            )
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
            Motor-vector sequences (:meth:`embedding.rollouts.Trajectories.sequences`).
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

        rng = np.random.default_rng(self.seed)
        idx, to_landmarks = select_landmarks(
            distances_to, len(seqs), big_l, self.landmark_method, rng
        )
        self.fit_times_ = {"distances": time.perf_counter() - t0}
        self.landmarks_ = [rows.sequences[i] for i in idx]
        return self._fit_landmarks(idx, to_landmarks)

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
        rng = np.random.default_rng(self.seed)
        idx, to_landmarks = select_landmarks(
            lambda i: d[:, i], d.shape[0], big_l, self.landmark_method, rng
        )
        self.landmarks_ = []
        return self._fit_landmarks(idx, to_landmarks)

    def _fit_landmarks(
        self, idx: npt.NDArray[np.int64], to_landmarks: npt.NDArray[np.float64]
    ) -> LandmarkMDS:
        block = to_landmarks[idx]
        block = (block + block.T) / 2.0  # DTW is symmetric; rounding-level asymmetry only
        np.fill_diagonal(block, 0.0)
        mds = ClassicalMDS(self.n_components, n_spectrum=self.n_spectrum).fit(block)
        self.landmark_indices_ = idx
        self.landmark_distances_ = to_landmarks
        self.landmark_points_ = mds.embedding_
        self.eigenvalues_ = mds.eigenvalues_
        self.spectrum_ = mds.spectrum_
        self.bottom_spectrum_ = mds.bottom_spectrum_
        self.weights_ = mds.weights_
        self.negative_share_ = mds.negative_share_
        self.n_clipped_ = mds.n_clipped_
        self.mean_squared_ = np.square(block).mean(axis=0)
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
        return triangulate(d, self.landmark_points_, self.eigenvalues_, self.mean_squared_)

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
