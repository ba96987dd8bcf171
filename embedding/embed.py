"""The second half of a measurement: MDS of a distance matrix (or of sequences), Procrustes.

:func:`embed_distances` embeds a distance matrix with classical (or landmark) MDS and measures
the Procrustes error against the true poses; :func:`embedding.pipeline.evaluate` and the
baselines (:mod:`embedding.baselines`) end in it. :func:`embed_sequences` is landmark MDS of
trajectories, without the full matrix: distances to the landmarks only. Both return an
:class:`~embedding.report.EmbeddingReport` without the policy's quality.
"""

from __future__ import annotations

import time

import numpy as np
import numpy.typing as npt

from smembed._timing import timed
from smembed.embedding.distances import DEFAULT_DISTANCE
from smembed.embedding.landmark import DEFAULT_DRAWS, LandmarkMDS
from smembed.embedding.mds import N_SPECTRUM, ClassicalMDS, check_distance_matrix
from smembed.embedding.procrustes import procrustes
from smembed.embedding.report import EmbeddingReport, MeasureInput, aliased_share, compute_measures

__all__ = ["MDS_METHODS", "embed_distances", "embed_sequences"]

#: ``embed_distances(mds=...)``.
MDS_METHODS = ("classical", "landmark")


def embed_distances(
    distances: npt.ArrayLike,
    poses: npt.ArrayLike,
    *,
    method: str,
    n_components: int = 2,
    n_spectrum: int = N_SPECTRUM,
    solver: str = "auto",
    timings: dict[str, float] | None = None,
    warnings: list[str] | None = None,
    mds: str = "classical",
    n_landmarks: int | None = None,
    landmark_method: str = "maxmin",
    seed: int | None = None,
    landmark_draws: int = DEFAULT_DRAWS,
) -> EmbeddingReport:
    """Classical (or landmark) MDS of ``distances`` and its Procrustes error against ``poses``.

    The shared second half of :func:`evaluate` and of the baselines.

    Parameters
    ----------
    distances : array-like of shape (n, n)
        See :func:`embedding.mds.check_distance_matrix`.
    poses : array-like of shape (n, d_pose)
        Ground truth of each row of ``distances``.
    method : str
        Stored in the report (what was measured; the MDS variant is ``mds``).
    n_components : int, default=2
        Embedding dimension; must be smaller than ``n``.
    n_spectrum : int, default=10
        Eigenvalues at each end of the spectrum (for ``weights`` and ``negative_share``).
    solver : {"auto", "eigh", "eigsh"}, default="auto"
        See :class:`embedding.mds.ClassicalMDS`.
    timings, warnings : optional
        Filled in further (``mds``, ``procrustes``) and stored in the report.
    mds : {"classical", "landmark"}, default="classical"
        ``"landmark"``: :class:`embedding.landmark.LandmarkMDS` on the matrix's landmark columns
        (cheaper MDS for a large matrix; :func:`evaluate` with ``method="landmark"`` also avoids
        computing the matrix). Named ``mds``, not ``method``, because ``method`` is the label.
    n_landmarks, landmark_method, seed, landmark_draws
        Of :class:`embedding.landmark.LandmarkMDS` (``landmark_draws``, default 3: its ``n_draws``).

    Returns
    -------
    EmbeddingReport
        Without policy quality.
    """
    timings = {} if timings is None else timings
    warnings = [] if warnings is None else warnings
    d = check_distance_matrix(distances)
    p = _check_poses(poses, d.shape[0])
    landmarks = (n_landmarks, landmark_method, seed, landmark_draws)
    with timed(timings, "mds"):
        fitted = _fit_mds(d, mds, n_components, n_spectrum, solver, landmarks)
    warnings.extend(_distance_warnings(d))
    report = _report(fitted, p, method, n_components, timings, warnings)
    report.distances = d
    report.measures["aliased_share"] = aliased_share(d, p)
    return report


def _fit_mds(
    d: npt.NDArray[np.float64],
    mds: str,
    n_components: int,
    n_spectrum: int,
    solver: str,
    landmarks: tuple[int | None, str, int | None, int],
) -> ClassicalMDS | LandmarkMDS:
    """Fit :func:`embed_distances`'s ``mds`` to the distance matrix ``d``.

    ``landmarks`` is ``(n_landmarks, landmark_method, seed, landmark_draws)`` of the landmark MDS.
    """
    n_landmarks, landmark_method, seed, landmark_draws = landmarks
    if mds not in MDS_METHODS:
        raise ValueError(f"mds must be one of {MDS_METHODS}; got {mds!r}.")
    if mds == "landmark":
        return LandmarkMDS(
            n_components,
            n_landmarks=n_landmarks,
            landmark_method=landmark_method,
            n_spectrum=n_spectrum,
            seed=seed,
            n_draws=landmark_draws,
        ).fit_distances(d)
    return ClassicalMDS(n_components, n_spectrum=n_spectrum, solver=solver).fit(d)


def _distance_warnings(d: npt.NDArray[np.float64]) -> list[str]:
    """Say when every distance is 0, or how many pairs of starts are at distance 0."""
    n = d.shape[0]
    off = ~np.eye(n, dtype=bool)
    if not np.any(d[off] > 0):
        return [
            "all trajectories identical: every distance is 0, the embedding has no spread and "
            "procrustes_error is 1.0 by definition."
        ]
    zero_pairs = int(np.sum(d[off] == 0)) // 2
    if zero_pairs:
        return [
            f"{zero_pairs} of {n * (n - 1) // 2} pairs of starts are at distance 0 "
            "(aliased: the distance cannot tell them apart)."
        ]
    return []


def _check_poses(poses: npt.ArrayLike, n: int) -> npt.NDArray[np.float64]:
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] != n:
        raise ValueError(
            f"poses must have shape (n, d_pose) with n = {n} (one per row of "
            f"distances); got shape {p.shape}."
        )
    return p


def _report(
    fitted: ClassicalMDS | LandmarkMDS,
    poses: npt.NDArray[np.float64],
    method: str,
    n_components: int,
    timings: dict[str, float],
    warnings: list[str],
) -> EmbeddingReport:
    """Build the report of a fitted MDS: clipped-eigenvalue warning, Procrustes, the fields."""
    if fitted.n_clipped_ and not any(w.startswith("all trajectories") for w in warnings):
        warnings.append(
            f"{fitted.n_clipped_} of the {n_components} top eigenvalues are <= 0; those "
            "coordinates are 0."
        )
    t0 = time.perf_counter()
    fit = procrustes(poses, fitted.embedding_)
    timings["procrustes"] = time.perf_counter() - t0
    landmark = fitted if isinstance(fitted, LandmarkMDS) else None
    errors = []
    if landmark is not None and len(landmark.draw_embeddings_) > 1:
        errors = [float(procrustes(poses, e).error) for e in landmark.draw_embeddings_]
    report = EmbeddingReport(
        method=method,
        points=fitted.embedding_,
        aligned_points=fit.aligned,
        poses=poses,
        eigenvalues=fitted.spectrum_,
        weights=fitted.weights_,
        negative_share=fitted.negative_share_,
        procrustes_error=fit.error,
        timings=timings,
        warnings=warnings,
        mds="classical" if landmark is None else "landmark",
        landmark_mds=landmark,
        landmark_errors=errors,
    )
    report.measures = compute_measures(
        MeasureInput(report, None, None, method, n_components, "auto", None)
    )
    return report


def embed_sequences(
    sequences: list[npt.NDArray[np.float64]],
    poses: npt.ArrayLike,
    *,
    method: str,
    distance: str = DEFAULT_DISTANCE,
    n_components: int = 2,
    n_spectrum: int = N_SPECTRUM,
    n_landmarks: int | None = None,
    landmark_method: str = "maxmin",
    seed: int | None = None,
    timings: dict[str, float] | None = None,
    warnings: list[str] | None = None,
    landmark_draws: int = DEFAULT_DRAWS,
) -> EmbeddingReport:
    """Landmark MDS of trajectories: distances to the landmarks only, then Procrustes.

    Parameters
    ----------
    sequences : list of ndarray of shape (length_i, d_motor)
        One per start (:meth:`embedding.trajectories.Trajectories.sequences`).
    poses : array-like of shape (n, d_pose)
    method : str
        Stored in the report.
    distance : {"dtw", "dtw-remaining"}, default="dtw"
    n_components, n_spectrum, n_landmarks, landmark_method, seed
        See :class:`embedding.landmark.LandmarkMDS`.
    timings, warnings : optional
        Filled in (``distances``: landmark choice and the ``n x L`` DTW; ``mds``: the landmark
        block's MDS and the triangulation; ``procrustes``) and stored in the report.
    landmark_draws : int, default=3
        ``n_draws`` of :class:`embedding.landmark.LandmarkMDS`; with more than one the report's
        ``landmark_errors`` holds each draw's error.

    Returns
    -------
    EmbeddingReport
        ``mds="landmark"``, ``distances=None``, ``landmark_mds`` the fitted map.
    """
    timings = {} if timings is None else timings
    warnings = [] if warnings is None else warnings
    p = _check_poses(poses, len(sequences))
    lmds = LandmarkMDS(
        n_components,
        n_landmarks=n_landmarks,
        landmark_method=landmark_method,
        distance=distance,
        n_spectrum=n_spectrum,
        seed=seed,
        n_draws=landmark_draws,
    )
    _fit_timed(lmds, sequences, timings)
    if not np.any(lmds.landmark_distances_ > 0):
        warnings.append(
            "all trajectories identical: every distance is 0, the embedding has no spread and "
            "procrustes_error is 1.0 by definition."
        )
    return _report(lmds, p, method, n_components, timings, warnings)


def _fit_timed(
    lmds: LandmarkMDS, sequences: list[npt.NDArray[np.float64]], timings: dict[str, float]
) -> None:
    """Fit ``lmds``; its distance seconds go to ``timings["distances"]``, the rest to ``"mds"``."""
    t0 = time.perf_counter()
    lmds.fit(sequences)
    elapsed = time.perf_counter() - t0
    timings["distances"] = timings.get("distances", 0.0) + lmds.fit_times_["distances"]
    timings["mds"] = elapsed - lmds.fit_times_["distances"]
