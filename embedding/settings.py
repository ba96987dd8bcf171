"""The measurement's settings: every default and every check in one place.

:class:`MeasurementSettings` holds how a policy is measured (the trajectory distance, the MDS,
the samples per start, the landmarks, ...) and checks the values when it is made;
:data:`DEFAULTS` holds the defaults. :func:`embedding.evaluate`,
:class:`embedding.callback.SensorimotorEmbeddingCallback` (at construction, so that a bad setting
fails before training) and ``smembed train`` (``resolve``, before anything is built) all go
through it, and take their signatures' defaults from :data:`DEFAULTS`: a default is changed here
and nowhere else. Errors are :class:`smembed._checks.ParameterError` naming the parameter, which
the command line words as its flag.

What can only be checked with the data (``n_components`` below the number of starts,
``n_landmarks`` at most it) is checked where the data are, by the measurement itself.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from smembed._checks import Bool, Int, OneOf, check
from smembed.embedding.distances import DEFAULT_DISTANCE, GRADED, DistanceFn, check_distance
from smembed.embedding.landmark import DEFAULT_DRAWS, LANDMARK_DISTANCES, LANDMARK_METHODS
from smembed.embedding.mds import N_SPECTRUM, SOLVERS
from smembed.embedding.quality import AGGREGATES

__all__ = ["DEFAULTS", "METHODS", "MeasurementSettings"]

#: ``evaluate(method=...)``: ``"auto"`` is ``"landmark"`` above
#: :data:`embedding.landmark.LANDMARK_ABOVE` starts (with a landmark-capable distance), else
#: ``"full"`` (all pairs and classical MDS).
METHODS = ("auto", "full", "landmark")


@dataclass(frozen=True)
class MeasurementSettings:
    """How a policy is measured, checked when made (:func:`embedding.evaluate`'s parameters).

    Parameters
    ----------
    distance : str or callable, default="dtw"
        A name in :data:`embedding.distances.DISTANCES` (``"dtw"``: the paper's) or a function
        from the sequences to an ``(n, n)`` matrix.
    n_components : int, default=2
        Embedding dimension.
    n_samples : int, default=1
        Trajectories per start (for stochastic policies or dynamics).
    aggregate : {"best", "mean"}, default="best"
        How the samples of a start are combined.
    deterministic : bool, default=True
        Passed to the policy's ``predict``.
    max_steps : int, optional
        Step cap of the rollouts (None: the env's).
    method : {"auto", "full", "landmark"}, default="auto"
        All pairs and classical MDS, or landmark MDS (:data:`METHODS`).
    n_landmarks : int, optional
        Landmarks per draw (None: ``min(200, n)``); checked when ``method`` is not ``"full"``.
    landmark_method : {"maxmin", "random"}, default="maxmin"
    landmark_draws : int, default=3
        Draws of the landmark MDS; checked when ``method`` is not ``"full"``.
    n_spectrum : int, default=10
        Eigenvalues kept for the scree.
    solver : {"auto", "eigh", "eigsh"}, default="auto"
        The eigen-solver of classical MDS.
    graded : str or callable or None, default="erp-cut"
        Distance of the graded measure (None: not computed).

    Raises
    ------
    ParameterError
        A value of the wrong type or out of range, naming the parameter.
    ValueError
        ``method="landmark"`` with a distance or aggregate landmark MDS cannot compute.
    """

    distance: str | DistanceFn = DEFAULT_DISTANCE
    n_components: int = 2
    n_samples: int = 1
    aggregate: str = "best"
    deterministic: bool = True
    max_steps: int | None = None
    method: str = "auto"
    n_landmarks: int | None = None
    landmark_method: str = "maxmin"
    landmark_draws: int = DEFAULT_DRAWS
    n_spectrum: int = N_SPECTRUM
    solver: str = "auto"
    graded: str | DistanceFn | None = GRADED

    def __post_init__(self) -> None:
        check_distance(self.distance)
        if self.graded is not None:
            check_distance(self.graded, "graded")
        check("n_components", self.n_components, Int(low=1))
        check("n_samples", self.n_samples, Int(low=1))
        check("aggregate", self.aggregate, OneOf(AGGREGATES))
        check("deterministic", self.deterministic, Bool())
        check("max_steps", self.max_steps, Int(low=1, none=True))
        check("method", self.method, OneOf(METHODS))
        check("landmark_method", self.landmark_method, OneOf(LANDMARK_METHODS))
        if self.method != "full":
            check("n_landmarks", self.n_landmarks, Int(low=1, none=True))
            check("landmark_draws", self.landmark_draws, Int(low=1))
        check("n_spectrum", self.n_spectrum, Int(low=1))
        check("solver", self.solver, OneOf(SOLVERS))
        if self.method == "landmark" and not self.landmark_ok:
            raise ValueError(
                f"method='landmark' needs distance in {LANDMARK_DISTANCES} and aggregate='best' "
                f"(or n_samples=1); got distance={self.label!r}, aggregate={self.aggregate!r}."
            )

    @property
    def landmark_ok(self) -> bool:
        """Whether landmark MDS can compute this measurement (its distance and aggregate)."""
        landmark_distance = isinstance(self.distance, str) and self.distance in LANDMARK_DISTANCES
        return landmark_distance and (self.aggregate == "best" or self.n_samples == 1)

    @property
    def label(self) -> str:
        """The distance's name (a callable's ``__name__``), as the report's ``method`` says it."""
        return check_distance(self.distance)

    def kwargs(self) -> dict[str, Any]:
        """Return the settings as keyword arguments of :func:`embedding.evaluate`."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: The defaults of every measurement: ``DEFAULTS.distance`` is ``"dtw"``, the paper's.
DEFAULTS = MeasurementSettings()
