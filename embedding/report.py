"""What one measurement returns: :class:`EmbeddingReport`, and the measures it carries.

Beside the paper's error every report carries what the number is made of (:data:`MEASURES`, in
:attr:`EmbeddingReport.measures`): coverage, the error over the starts that reached the goal,
the share of aliased pairs, the graded error and the landmark spread. A new measure is one
:class:`Measure` appended to :data:`MEASURES`; the callback's CSV and TensorBoard and the
experiment tables pick it up from there.

The report and the measures share a module because each reads the other: the report's
:meth:`EmbeddingReport.to_dict` names every measure's tag, and a measure reads the report.
:mod:`embedding.pipeline` re-exports these names.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from smembed.embedding.distances import DistanceFn, trajectory_distances
from smembed.embedding.landmark import LandmarkMDS
from smembed.embedding.mds import N_SPECTRUM, ClassicalMDS
from smembed.embedding.procrustes import procrustes
from smembed.embedding.rollouts import Trajectories

__all__ = [
    "MEASURES",
    "EmbeddingReport",
    "Measure",
    "MeasureInput",
    "aliased_share",
    "compute_measures",
]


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
