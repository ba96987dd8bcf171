"""The whole measurement in one call: rollouts, trajectory distances, classical MDS, Procrustes.

:func:`evaluate` is the paper's pipeline (section IV): roll the policy out from every start pose
to the goal, compare the motor-vector sequences pairwise (DTW by default), embed the distance
matrix with classical MDS and measure the Procrustes error against the true start poses. It never
crashes on a poor policy: what went wrong is in :attr:`EmbeddingReport.warnings`.

Here are :func:`evaluate`, its checks and its two ways to embed (all pairs, landmarks); the parts
it is made of live by what they do, and this module re-exports their names:

- :mod:`embedding.report`: :class:`EmbeddingReport` and what the number is made of
  (:data:`MEASURES`, in :attr:`EmbeddingReport.measures`): coverage, the error over the starts
  that reached the goal, the share of aliased pairs and the graded error. A new measure is one
  :class:`Measure` appended to :data:`MEASURES`; the callback's CSV and TensorBoard and the
  experiment tables pick it up from there.
- :mod:`embedding.embed`: :func:`embed_distances` and :func:`embed_sequences`, MDS and
  Procrustes, the second half shared with the baselines.
- :mod:`embedding.quality`: :func:`policy_quality`, and the rollout that starts both evaluations.
- :mod:`embedding.ballistic`: :func:`evaluate_ballistic`, the paper's ballistic special case (no
  MDS).

:mod:`embedding.baselines` returns the same :class:`EmbeddingReport` for the baselines.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed._checks import OneOf, check
from smembed._timing import timed
from smembed.embedding.ballistic import evaluate_ballistic
from smembed.embedding.distances import DISTANCES, GRADED, DistanceFn, trajectory_distances
from smembed.embedding.embed import MDS_METHODS as MDS_METHODS
from smembed.embedding.embed import embed_distances, embed_sequences
from smembed.embedding.landmark import (
    DEFAULT_DRAWS,
    LANDMARK_ABOVE,
    LANDMARK_DISTANCES,
    LANDMARK_METHODS,
    _check_int,
)
from smembed.embedding.mds import N_SPECTRUM
from smembed.embedding.protocol import Policy, check_sensorimotor_env
from smembed.embedding.quality import AGGREGATES, _finish, policy_quality
from smembed.embedding.quality import _rollout_head as _rollout_head
from smembed.embedding.report import (
    MEASURES,
    EmbeddingReport,
    Measure,
    MeasureInput,
    compute_measures,
)
from smembed.embedding.report import aliased_share as aliased_share
from smembed.embedding.rollouts import Trajectories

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

#: ``evaluate(method=...)``: ``"auto"`` is ``"landmark"`` above :data:`LANDMARK_ABOVE` starts
#: (with a landmark-capable distance), else ``"full"`` (all pairs and classical MDS).
METHODS = ("auto", "full", "landmark")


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
