"""The whole measurement in one call: rollouts, trajectory distances, classical MDS, Procrustes.

:func:`evaluate` is the paper's pipeline (section IV): roll the policy out from every start pose
to the goal, compare the motor-vector sequences pairwise (DTW by default), embed the distance
matrix with classical MDS and measure the Procrustes error against the true start poses. It never
crashes on a poor policy: what went wrong is in :attr:`EmbeddingReport.warnings`.

Beside the paper's error every report carries what the number is made of
(:data:`MEASURES`, in :attr:`EmbeddingReport.measures`): coverage, the error over the starts
that reached the goal, the share of aliased pairs and the graded error. A new measure is one
:class:`Measure` appended to :data:`MEASURES`; the callback's CSV and TensorBoard and the
experiment tables pick it up from there.
:func:`evaluate_ballistic` is the paper's ballistic special case (no MDS), and
:mod:`embedding.baselines` returns the same :class:`EmbeddingReport` for the baselines.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed._checks import OneOf, check
from smembed._timing import timed
from smembed.embedding.distances import DISTANCES, GRADED, DistanceFn, trajectory_distances
from smembed.embedding.landmark import (
    DEFAULT_DRAWS,
    LANDMARK_ABOVE,
    LANDMARK_DISTANCES,
    LANDMARK_METHODS,
    LandmarkMDS,
    _check_int,
)
from smembed.embedding.mds import N_SPECTRUM, ClassicalMDS, check_distance_matrix
from smembed.embedding.procrustes import procrustes
from smembed.embedding.protocol import Policy, check_sensorimotor_env
from smembed.embedding.rollouts import Trajectories, rollout

__all__ = [
    "AGGREGATES",
    "MEASURES",
    "EmbeddingReport",
    "Measure",
    "embed_distances",
    "embed_sequences",
    "evaluate",
    "evaluate_ballistic",
    "policy_quality",
]

AGGREGATES = ("best", "mean")
#: ``evaluate(method=...)``: ``"auto"`` is ``"landmark"`` above :data:`LANDMARK_ABOVE` starts
#: (with a landmark-capable distance), else ``"full"`` (all pairs and classical MDS).
METHODS = ("auto", "full", "landmark")
#: ``embed_distances(mds=...)``.
MDS_METHODS = ("classical", "landmark")


@dataclass
class EmbeddingReport:
    """Everything one measurement produced.

    Attributes
    ----------
    method : str
        What was measured: ``"sensorimotor:<distance>"``, ``"ballistic"``, or a baseline's name.
    points : ndarray of shape (n, k)
        The embedding, one row per start (in start order).
    aligned_points : ndarray of shape (n, d)
        ``points`` after the Procrustes fit, in the poses' frame and scale (``d = max(k, d_pose)``;
        the poses are zero-padded when ``k > d_pose``).
    poses : ndarray of shape (n, d_pose)
        Ground-truth start poses.
    eigenvalues : ndarray of shape (m,)
        The ``m`` (up to 10) largest eigenvalues of the double-centred matrix, descending
        (ballistic: of the points' Gram matrix).
    weights : ndarray of shape (m,)
        Their normalised weights, the scree plot (:mod:`embedding.mds`).
    negative_share : float
        Share of the negative end of the spectrum (:mod:`embedding.mds`); 0 for ballistic.
    procrustes_error : float
        ``scipy.spatial.procrustes`` disparity in [0, 1]; 1.0 when the embedding has no spread.
    success_rate, mean_length, mean_score : float or None
        Fraction of trajectories that reached the goal, mean number of actions (capped ones
        count their cap) and mean score, over the trajectories the embedding used (all samples
        for ``aggregate="mean"``, the best per start for ``"best"``). None without a policy.
    optimality : float or None
        SPL (success weighted by path length, Anderson et al. 2018): the mean over trajectories of
        ``reached * shortest / max(length, shortest)``, 1 exactly when every start reaches the goal
        on a shortest path. None where the env has no ``shortest_path_lengths``.
    timings : dict of str to float
        Seconds per stage (``rollout``, ``distances``, ``mds``, ``procrustes``; baselines name
        theirs) and ``total``.
    warnings : list of str
        What a reader of the number should know (no start reached the goal, all trajectories
        identical, aliased starts, clipped eigenvalues, dropped starts).
    distances : ndarray of shape (n, n) or None
        The distance matrix that was embedded.
    trajectories : Trajectories or None
        The rollouts (all samples), when there were any.
    measures : dict of str to float or None
        What the error is made of, by :data:`MEASURES` name (``coverage``, ``error_reached``,
        ``aliased_share``, ``graded_error``); None where a measure does not apply (a baseline
        has no coverage, landmark MDS has no full matrix) or cannot be computed (fewer than
        three starts reached the goal).
    mds : {"classical", "landmark"}
        Which MDS made ``points``; for ``"landmark"`` the eigenvalues and weights are the
        landmark block's (:mod:`embedding.landmark`), ``distances`` is None and a line of
        ``warnings`` says how many landmarks were used and why.
    landmark_mds : LandmarkMDS or None
        The fitted landmark MDS: ``report.landmark_mds.transform(sequences)`` embeds new
        trajectories into this map (out of sample).
    landmark_errors : list of float
        Landmark MDS with more than one draw (``landmark_draws``): the Procrustes error of each
        draw's landmarks alone, in draw order (``procrustes_error`` is the map from all of
        them); their standard deviation is the ``landmark_spread`` measure. Empty otherwise.
    """

    method: str
    points: npt.NDArray[np.float64]
    aligned_points: npt.NDArray[np.float64]
    poses: npt.NDArray[np.float64]
    eigenvalues: npt.NDArray[np.float64]
    weights: npt.NDArray[np.float64]
    negative_share: float
    procrustes_error: float
    success_rate: float | None = None
    mean_length: float | None = None
    mean_score: float | None = None
    optimality: float | None = None
    timings: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    distances: npt.NDArray[np.float64] | None = None
    trajectories: Trajectories | None = None
    mds: str = "classical"
    landmark_mds: LandmarkMDS | None = None
    measures: dict[str, float | None] = field(default_factory=dict)
    landmark_errors: list[float] = field(default_factory=list)

    @property
    def n_points(self) -> int:
        """Number of embedded starts."""
        return int(self.points.shape[0])

    @property
    def coverage(self) -> float | None:
        """Share of starts whose trajectory reached the goal (:data:`MEASURES`)."""
        return self.measures.get("coverage")

    @property
    def error_reached(self) -> float | None:
        """Procrustes error of the starts that reached the goal, embedded alone."""
        return self.measures.get("error_reached")

    @property
    def aliased_share(self) -> float | None:
        """Share of pairs of distinct starts at distance 0."""
        return self.measures.get("aliased_share")

    @property
    def landmark_spread(self) -> float | None:
        """Standard deviation of the landmark error over landmark draws (:data:`MEASURES`)."""
        return self.measures.get("landmark_spread")

    @property
    def graded_error(self) -> float | None:
        """Procrustes error under the graded distance (:data:`embedding.distances.GRADED`)."""
        return self.measures.get("graded_error")

    def to_dict(self, n_weights: int = N_SPECTRUM) -> dict[str, float]:
        """Scalars for logging (TensorBoard, CSV), with their tag names.

        ``embedding/procrustes_error``, ``embedding/negative_share``, ``embedding/weight_1`` ..
        ``embedding/weight_<n_weights>`` (as many as were computed), ``embedding/n_points``,
        ``embedding/n_warnings``, ``policy/success_rate``, ``policy/mean_length``,
        ``policy/mean_score``, ``policy/optimality``, the tag of every :data:`MEASURES` entry
        (``policy/coverage``, ``embedding/error_reached``, ``embedding/aliased_share``,
        ``embedding/graded_error``; those that are not None) and ``time/<stage>`` in seconds.
        """
        out: dict[str, float] = {
            "embedding/procrustes_error": float(self.procrustes_error),
            "embedding/negative_share": float(self.negative_share),
        }
        for measure in MEASURES:
            value = self.measures.get(measure.name)
            if value is not None:
                out[measure.tag] = float(value)
        for i, w in enumerate(self.weights[:n_weights], start=1):
            out[f"embedding/weight_{i}"] = float(w)
        out["embedding/n_points"] = float(self.n_points)
        if self.landmark_mds is not None:
            out["embedding/n_landmarks"] = float(len(self.landmark_mds.landmark_indices_))
        out["embedding/n_warnings"] = float(len(self.warnings))
        for name in ("success_rate", "mean_length", "mean_score", "optimality"):
            value = getattr(self, name)
            if value is not None:
                out[f"policy/{name}"] = float(value)
        for stage, seconds in self.timings.items():
            out[f"time/{stage}"] = float(seconds)
        return out


@dataclass
class MeasureInput:
    """What a :class:`Measure` may look at (nothing of the policy but its trajectories)."""

    report: EmbeddingReport
    """The report so far: ``distances``, ``poses``, ``procrustes_error``."""
    reached: npt.NDArray[np.bool_] | None
    """Per start, whether its embedded trajectory reached the goal (None: no policy)."""
    sequences: list[list[npt.NDArray[np.float64]]] | None
    """Per sample, the motor-vector sequences of every start (None: no policy)."""
    distance: str | DistanceFn
    n_components: int
    solver: str
    graded: str | DistanceFn | None


@dataclass(frozen=True)
class Measure:
    """One column beside the paper's error: a name, a TensorBoard tag and how it is computed."""

    name: str
    tag: str
    description: str
    compute: Callable[[MeasureInput], float | None]


def _coverage(m: MeasureInput) -> float | None:
    return None if m.reached is None else float(np.mean(m.reached))


def _error_subset(
    d: npt.NDArray[np.float64],
    poses: npt.NDArray[np.float64],
    keep: npt.NDArray[np.bool_],
    n_components: int,
    solver: str,
) -> float | None:
    """Procrustes error of the rows ``keep`` of ``d`` embedded by themselves."""
    k = int(keep.sum())
    if k < max(3, n_components + 1):
        return None
    sub = d[np.ix_(keep, keep)]
    mds = ClassicalMDS(n_components, n_spectrum=min(10, k), solver=solver).fit(sub)
    return float(procrustes(poses[keep], mds.embedding_).error)


def _error_reached(m: MeasureInput) -> float | None:
    if m.reached is None or m.report.distances is None:
        return None
    if m.reached.all():
        return float(m.report.procrustes_error)
    return _error_subset(m.report.distances, m.report.poses, m.reached, m.n_components, m.solver)


def aliased_share(distances: npt.ArrayLike, poses: npt.ArrayLike) -> float | None:
    """Share of the pairs of distinct starts (different poses) whose distance is 0.

    Parameters
    ----------
    distances : array-like of shape (n, n)
    poses : array-like of shape (n, d_pose)

    Returns
    -------
    float or None
        None when no two starts differ.
    """
    d = np.asarray(distances, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64)
    i, j = np.triu_indices(d.shape[0], k=1)
    distinct = np.any(p[i] != p[j], axis=1)
    if not distinct.any():
        return None
    return float(np.mean(d[i, j][distinct] == 0))


def _aliased(m: MeasureInput) -> float | None:
    if m.report.distances is None:
        return None
    return aliased_share(m.report.distances, m.report.poses)


def _graded_error(m: MeasureInput) -> float | None:
    if m.graded is None or m.sequences is None:
        return None
    if m.graded == m.distance:
        return float(m.report.procrustes_error)
    d = np.mean([trajectory_distances(s, m.graded, reached=m.reached) for s in m.sequences], axis=0)
    mds = ClassicalMDS(m.n_components, solver=m.solver).fit(d)
    return float(procrustes(m.report.poses, mds.embedding_).error)


def _landmark_spread(m: MeasureInput) -> float | None:
    errors = m.report.landmark_errors
    return float(np.std(errors, ddof=1)) if len(errors) > 1 else None


#: The measures every report carries beside the paper's ``procrustes_error``, in column order.
MEASURES: list[Measure] = [
    Measure(
        "coverage",
        "policy/coverage",
        "share of starts whose embedded trajectory reached the goal",
        _coverage,
    ),
    Measure(
        "error_reached",
        "embedding/error_reached",
        "Procrustes error of the starts that reached the goal, their distances embedded alone",
        _error_reached,
    ),
    Measure(
        "aliased_share",
        "embedding/aliased_share",
        "share of the pairs of distinct starts at distance 0 (the distance cannot tell them apart)",
        _aliased,
    ),
    Measure(
        "graded_error",
        "embedding/graded_error",
        "Procrustes error of the same trajectories under the graded distance "
        "(embedding.distances.GRADED)",
        _graded_error,
    ),
    Measure(
        "landmark_spread",
        "embedding/landmark_spread",
        "landmark MDS only: standard deviation (ddof=1) of the Procrustes error of each landmark "
        "draw alone (EmbeddingReport.landmark_errors); how far one draw's error can be from "
        "another's",
        _landmark_spread,
    ),
]


def compute_measures(context: MeasureInput) -> dict[str, float | None]:
    """Every :data:`MEASURES` entry of one report."""
    return {m.name: m.compute(context) for m in MEASURES}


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
    distance: str = "dtw",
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
        One per start (:meth:`embedding.rollouts.Trajectories.sequences`).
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


def policy_quality(
    trajectories: Trajectories, env: Any
) -> tuple[float, float, float, float | None, list[str]]:
    """Success rate, mean length, mean score, optimality (SPL) and warnings of rollouts.

    Parameters
    ----------
    trajectories : Trajectories
        Over all their samples.
    env : gymnasium.Env
        For ``shortest_path_lengths`` (optional protocol part).

    Returns
    -------
    success_rate, mean_length, mean_score, optimality, warnings
        ``optimality`` is None when the env has no ``shortest_path_lengths``; see
        :class:`EmbeddingReport`.
    """
    reached, lengths = trajectories.reached, trajectories.lengths
    warnings: list[str] = []
    n = reached.size
    if not reached.any():
        warnings.append(f"no start reached the goal (0 of {n} trajectories).")
    elif not reached.all():
        warnings.append(f"{n - int(reached.sum())} of {n} trajectories did not reach the goal.")
    base = getattr(env, "unwrapped", env)
    ended = trajectories.terminated
    if getattr(base, "guesses_success", False) and ended is not None and not reached.any():
        n_ended = int(ended.sum())
        if n_ended:
            warnings.append(
                f"success is guessed: {n_ended} of {n} trajectories terminated and the default "
                "rule (info['is_success'], else terminated with reward > 0) counted none as a "
                "success; if the goal pays reward <= 0, give the adapter is_success=."
            )
    optimality = None
    shortest_fn = getattr(base, "shortest_path_lengths", None)
    if callable(shortest_fn):
        shortest = np.asarray(shortest_fn(trajectories.starts), dtype=np.float64)[:, None]
        longest = np.maximum(lengths, shortest)
        ratio = np.divide(shortest, longest, out=np.ones(lengths.shape), where=longest > 0)
        optimality = float(np.mean(reached * ratio))
    return (
        float(reached.mean()),
        float(lengths.mean()),
        float(trajectories.scores.mean()),
        optimality,
        warnings,
    )


def _check_distance(distance: Any, name: str = "distance") -> str:
    if callable(distance):
        return getattr(distance, "__name__", "callable")
    if not isinstance(distance, str) or distance not in DISTANCES:
        raise ValueError(
            f"{name} must be one of {sorted(DISTANCES)} or a callable; got {distance!r}."
        )
    return distance


def evaluate(
    policy: Policy,
    env: Any,
    starts: npt.ArrayLike | None = None,
    *,
    distance: str | DistanceFn = "dtw",
    n_components: int = 2,
    n_samples: int = 1,
    aggregate: str = "best",
    deterministic: bool = True,
    max_steps: int | None = None,
    seed: int | None = None,
    n_starts: int | None = None,
    n_spectrum: int = N_SPECTRUM,
    solver: str = "auto",
    method: str = "auto",
    n_landmarks: int | None = None,
    landmark_method: str = "maxmin",
    graded: str | DistanceFn | None = GRADED,
    landmark_draws: int = DEFAULT_DRAWS,
) -> EmbeddingReport:
    """Sensorimotor embedding of ``policy`` on ``env`` and its Procrustes error.

    Parameters
    ----------
    policy : Policy
        Anything with SB3's batched ``predict`` (:mod:`embedding.protocol`).
    env : gymnasium.Env
        Offers the sensorimotor protocol; copied, not stepped (:func:`embedding.rollouts.rollout`).
    starts, n_samples, deterministic, max_steps, seed, n_starts
        How trajectories are rolled out, as in :func:`embedding.rollouts.rollout` (default: the
        starts ``env.unwrapped.evaluation_starts(n=n_starts)``, one sample, deterministic, the
        env's step cap). ``seed`` also seeds the choice of landmarks.
    distance : str or callable, default="dtw"
        A name in :data:`embedding.distances.DISTANCES` (``"dtw"``, the paper's;
        ``"dtw-remaining"``; ``"goal-aligned"``) or a function from the sequences (each ending
        with a zero motor vector) to an ``(n, n)`` matrix
        (:func:`embedding.distances.trajectory_distances`).
    aggregate : {"best", "mean"}, default="best"
        With ``n_samples > 1``: ``"best"`` embeds the highest-scoring sample of each start (the
        paper's epsilon-gradient), ``"mean"`` the average of the per-sample distance matrices.
    n_components, n_spectrum, solver
        Embedding dimension (2), eigenvalues kept (10) and eigen-solver (``"auto"``) of MDS, as
        in :func:`embed_distances`.
    method : {"auto", "full", "landmark"}, default="auto"
        ``"full"``: the paper's all-pairs distances and classical MDS. ``"landmark"``: distances
        to landmarks only and landmark MDS (:class:`embedding.landmark.LandmarkMDS`; ``distance``
        ``"dtw"`` or ``"dtw-remaining"``, one sample or ``aggregate="best"``). ``"auto"``:
        ``"landmark"`` above :data:`embedding.landmark.LANDMARK_ABOVE` (3,000) starts where it
        applies, else ``"full"``; the report's ``mds`` and a line of its ``warnings`` say which.
    graded : str or callable or None, default=embedding.distances.GRADED
        Distance of the ``graded_error`` measure (None: not computed; landmark MDS has none).
    n_landmarks, landmark_method, landmark_draws : optional
        Of the landmark MDS: ``min(200, n)`` landmarks per draw, chosen by ``"maxmin"``, in 3
        draws (``n_draws`` of :class:`embedding.landmark.LandmarkMDS`). The map uses every draw's
        landmarks; each draw alone gives one error (``landmark_errors``) and their spread (the
        ``landmark_spread`` measure) says how much one draw's error can be trusted. 1 draw: no
        spread, a third of the distances.

    Returns
    -------
    EmbeddingReport
        With :attr:`EmbeddingReport.measures` (:data:`MEASURES`).

    Raises
    ------
    ValueError
        An env without the protocol, fewer than two starts, ``n_components >= n``, a bad option.
    """
    t_start = time.perf_counter()
    spec = _Spec(distance, n_components, n_spectrum, solver, graded)
    landmarks = (n_landmarks, landmark_method, seed, landmark_draws)
    landmark_ok = _check_evaluate(env, spec, aggregate, method, landmarks, n_samples)
    timings: dict[str, float] = {}
    trajs = _rollout_head(
        policy, env, starts, timings, n_components, n_samples=n_samples,
        deterministic=deterministic, max_steps=max_steps, seed=seed, n_starts=n_starts,
    )  # fmt: skip
    report, used = _embed(trajs, spec, method, landmark_ok, aggregate, landmarks, timings)
    return _finish(report, policy_quality(used, env), trajs, t_start)


def _check_evaluate(
    env: Any,
    spec: _Spec,
    aggregate: str,
    method: str,
    landmarks: tuple[int | None, str, int | None, int],
    n_samples: int,
) -> bool:
    """Validate :func:`evaluate`'s arguments; return whether landmark MDS applies.

    ``landmarks`` is ``(n_landmarks, landmark_method, seed, landmark_draws)``.
    """
    _, landmark_method, _, landmark_draws = landmarks
    check_sensorimotor_env(env)
    _check_distance(spec.distance)
    if spec.graded is not None:
        _check_distance(spec.graded, "graded")
    check("aggregate", aggregate, OneOf(AGGREGATES))
    landmark_ok = _check_method(method, landmark_method, spec.distance, aggregate, n_samples)
    if method != "full":
        _check_int("landmark_draws", landmark_draws, 1)
    return landmark_ok


def _embed(
    trajs: Trajectories,
    spec: _Spec,
    method: str,
    landmark_ok: bool,
    aggregate: str,
    landmarks: tuple[int | None, str, int | None, int],
    timings: dict[str, float],
) -> tuple[EmbeddingReport, Trajectories]:
    """:func:`evaluate`'s MDS (``method``; ``"auto"`` by size); the report and what it embeds.

    ``landmarks`` is ``(n_landmarks, landmark_method, seed, landmark_draws)``.
    """
    auto = method == "auto" and landmark_ok and trajs.n_starts > LANDMARK_ABOVE
    if method == "landmark" or auto:
        n_landmarks, landmark_method, seed, draws = landmarks
        return _embed_by_landmarks(
            trajs, spec, (n_landmarks, landmark_method, seed, auto, draws), timings
        )
    return _embed_all_pairs(trajs, spec, aggregate, timings)


@dataclass(frozen=True)
class _Spec:
    """What :func:`evaluate` measures with: the distance, the MDS, the graded distance."""

    distance: str | DistanceFn
    n_components: int
    n_spectrum: int
    solver: str
    graded: str | DistanceFn | None

    def measure_options(self) -> tuple[str | DistanceFn, int, str, str | DistanceFn | None]:
        """Return the last four fields of :class:`MeasureInput`."""
        return self.distance, self.n_components, self.solver, self.graded

    @property
    def label(self) -> str:
        """The distance's name (a callable's ``__name__``), as the report's ``method`` says it."""
        return _check_distance(self.distance)


def _embed_by_landmarks(
    trajs: Trajectories,
    spec: _Spec,
    landmarks: tuple[int | None, str, int | None, bool, int],
    timings: dict[str, float],
) -> tuple[EmbeddingReport, Trajectories]:
    """``method="landmark"``: landmark MDS of the best samples; the report and what it embeds.

    ``landmarks`` is ``(n_landmarks, landmark_method, seed, auto, landmark_draws)``.
    """
    n_landmarks, landmark_method, seed, auto, draws = landmarks
    used = trajs.best()
    report = embed_sequences(
        used.sequences(0),
        trajs.starts,
        method=f"sensorimotor:{spec.label}",
        distance=str(spec.distance),
        n_components=spec.n_components,
        n_spectrum=spec.n_spectrum,
        n_landmarks=n_landmarks,
        landmark_method=landmark_method,
        seed=seed,
        timings=timings,
        landmark_draws=draws,
    )
    _say_landmarks(report, auto, landmark_method)
    reached = np.asarray(used.reached.all(axis=1), dtype=bool)
    _, n_components, solver, _ = spec.measure_options()
    report.measures = compute_measures(
        MeasureInput(report, reached, None, spec.distance, n_components, solver, None)
    )
    return report, used


def _embed_all_pairs(
    trajs: Trajectories, spec: _Spec, aggregate: str, timings: dict[str, float]
) -> tuple[EmbeddingReport, Trajectories]:
    """``method="full"``: all-pairs distances and classical MDS; the report and what it embeds."""
    t0 = time.perf_counter()
    used = trajs.best() if aggregate == "best" else trajs
    # A start counts as reached when its embedded trajectory did: the best sample, or every
    # sample whose distances are averaged.
    reached: npt.NDArray[np.bool_] = np.asarray(used.reached.all(axis=1), dtype=bool)
    sequences = [used.sequences(s) for s in range(used.n_samples)]
    d = np.mean(
        [trajectory_distances(seqs, distance=spec.distance, reached=reached) for seqs in sequences],
        axis=0,
    )
    timings["distances"] = time.perf_counter() - t0
    report = embed_distances(
        d,
        trajs.starts,
        method=f"sensorimotor:{spec.label}",
        n_components=spec.n_components,
        n_spectrum=spec.n_spectrum,
        solver=spec.solver,
        timings=timings,
    )
    with timed(timings, "measures"):
        report.measures = compute_measures(
            MeasureInput(report, reached, sequences, *spec.measure_options())
        )
    return report, used


def _check_method(
    method: str, landmark_method: str, distance: Any, aggregate: str, n_samples: int
) -> bool:
    """Validate ``method`` and ``landmark_method``; return whether landmark MDS applies."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}.")
    if landmark_method not in LANDMARK_METHODS:
        raise ValueError(
            f"landmark_method must be one of {LANDMARK_METHODS}; got {landmark_method!r}."
        )
    landmark_ok = distance in LANDMARK_DISTANCES and (aggregate == "best" or n_samples == 1)
    if method == "landmark" and not landmark_ok:
        raise ValueError(
            f"method='landmark' needs distance in {LANDMARK_DISTANCES} and aggregate='best' (or "
            f"n_samples=1); got distance={_check_distance(distance)!r}, aggregate={aggregate!r}."
        )
    return landmark_ok


def _say_landmarks(report: EmbeddingReport, auto: bool, landmark_method: str) -> None:
    """Add the line that says the report is landmark MDS, and why."""
    why = f"method='auto' above {LANDMARK_ABOVE} starts" if auto else "method='landmark'"
    lmds = report.landmark_mds
    assert lmds is not None
    big_l = len(lmds.landmark_indices_)
    draws = lmds.draw_landmarks_
    of = f" ({len(draws)} draws of {len(draws[0])})" if len(draws) > 1 else ""
    line = (
        f"landmark MDS ({why}): distances to {big_l} {landmark_method} landmarks{of} of "
        f"{report.n_points} starts, not all pairs; the scree is the landmarks'."
    )
    if report.landmark_errors:
        each = ", ".join(f"{e:.4f}" for e in report.landmark_errors)
        line += f" Error of each draw alone: {each} (sd {report.landmark_spread:.4f})."
    report.warnings.append(line)


def _finish(
    report: EmbeddingReport,
    quality: tuple[float, float, float, float | None, list[str]],
    trajs: Trajectories,
    t_start: float,
) -> EmbeddingReport:
    """Put the policy's quality (:func:`policy_quality`) and the trajectories into the report.

    The quality's warnings come first, as they were measured first.
    """
    success, length, score, optimality, warnings = quality
    report.success_rate, report.mean_length, report.mean_score = success, length, score
    report.optimality = optimality
    report.warnings[:0] = warnings
    report.trajectories = trajs
    report.timings["total"] = time.perf_counter() - t_start
    return report


def _rollout_head(
    policy: Policy,
    env: Any,
    starts: npt.ArrayLike | None,
    timings: dict[str, float],
    n_components: int,
    **kwargs: Any,
) -> Trajectories:
    """Roll out, timed: the head :func:`evaluate` and :func:`evaluate_ballistic` share.

    ``kwargs`` go to :func:`rollout`; ``timings["rollout"]`` gets its seconds. Raises
    ``ValueError`` when there are fewer than two starts or ``n_components`` does not fit them.
    """
    with timed(timings, "rollout"):
        trajs = rollout(policy, env, starts, **kwargs)
    _check_count(trajs.n_starts, n_components)
    return trajs


def _check_count(n: int, n_components: int) -> None:
    if n == 1:
        raise ValueError("there is one trajectory only; embedding needs at least 2 starts.")
    if not isinstance(n_components, (int, np.integer)) or not 1 <= n_components < n:
        raise ValueError(
            f"n_components must be an int in [1, n - 1] = [1, {n - 1}] for {n} starts; got "
            f"{n_components!r}."
        )


def evaluate_ballistic(
    policy: Policy,
    env: Any,
    starts: npt.ArrayLike | None = None,
    *,
    n_samples: int = 1,
    aggregate: str = "best",
    deterministic: bool = True,
    seed: int | None = None,
    n_starts: int | None = None,
    n_spectrum: int = N_SPECTRUM,
) -> EmbeddingReport:
    """Measure the ballistic special case (paper, IV.B): each start's jump is its coordinate.

    ``policy`` is rolled out for **one** step from every start; the embedding of a start is the
    motor vector of that single action (zero for a start on the goal), with no distances and no
    MDS. Its ``eigenvalues`` are those of the centred points' Gram matrix (the squared singular
    values, padded with zeros), so the scree plot compares with MDS embeddings; the
    ``negative_share`` is 0.

    Parameters
    ----------
    policy, env, starts, deterministic, seed, n_starts
        As in :func:`evaluate`.
    n_samples : int, default=1
        Jumps per start (stochastic policies).
    aggregate : {"best", "mean"}, default="best"
        ``"best"``: the highest-scoring jump per start; ``"mean"``: the mean motor vector.
    n_spectrum : int, default=10
        Eigenvalues reported.

    Returns
    -------
    EmbeddingReport
        ``method="ballistic"``; ``success_rate`` tells how many jumps landed on the goal.
    """
    t_start = time.perf_counter()
    check("aggregate", aggregate, OneOf(AGGREGATES))
    timings: dict[str, float] = {}
    trajs = _rollout_head(
        policy, env, starts, timings, 1, n_samples=n_samples, deterministic=deterministic,
        max_steps=1, seed=seed, n_starts=n_starts,
    )  # fmt: skip
    used = trajs.best() if aggregate == "best" else trajs
    points = np.array(
        [np.mean([m.sum(axis=0) for m in per_start], axis=0) for per_start in used.motor]
    ).reshape(trajs.n_starts, trajs.d_motor)
    eig = _jump_spectrum(points, n_spectrum)
    same = "all ballistic actions identical: procrustes_error is 1.0 by definition."
    with timed(timings, "procrustes"):
        fit = procrustes(trajs.starts, points)
    report = EmbeddingReport(
        method="ballistic", points=points, aligned_points=fit.aligned, poses=trajs.starts,
        eigenvalues=eig, weights=eig / eig.sum() if eig.sum() > 0 else np.zeros_like(eig),
        negative_share=0.0, procrustes_error=fit.error, timings=timings,
        warnings=[] if eig.sum() > 0 else [same],
    )  # fmt: skip
    _ballistic_measures(report, np.asarray(used.reached.all(axis=1), dtype=bool))
    return _finish(report, policy_quality(used, env), trajs, t_start)


def _jump_spectrum(points: npt.NDArray[np.float64], n_spectrum: int) -> npt.NDArray[np.float64]:
    """Return the ``n_spectrum`` top eigenvalues of the centred points' Gram matrix (padded)."""
    sv = np.linalg.svd(points - points.mean(axis=0), compute_uv=False) ** 2
    m = min(n_spectrum, len(points))
    eig = np.zeros(m)
    eig[: min(m, sv.size)] = sv[:m]
    return eig


def _ballistic_measures(report: EmbeddingReport, reached: npt.NDArray[np.bool_]) -> None:
    """Set coverage, and the error over the reached starts as their own Procrustes fit."""
    report.measures = compute_measures(
        MeasureInput(report, reached, None, "ballistic", 1, "auto", None)
    )
    if reached.sum() >= 3:
        report.measures["error_reached"] = float(
            procrustes(report.poses[reached], report.points[reached]).error
        )
