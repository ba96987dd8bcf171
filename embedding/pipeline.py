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
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed._timing import timed
from smembed.embedding.ballistic import evaluate_ballistic
from smembed.embedding.distances import DistanceFn, trajectory_distances
from smembed.embedding.embed import MDS_METHODS as MDS_METHODS
from smembed.embedding.embed import embed_distances, embed_sequences
from smembed.embedding.landmark import LANDMARK_ABOVE
from smembed.embedding.protocol import Policy
from smembed.embedding.quality import AGGREGATES, _check_count, _finish, policy_quality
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
from smembed.embedding.settings import DEFAULTS, MeasurementSettings
from smembed.embedding.settings import METHODS as METHODS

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


def evaluate(
    policy: Policy,
    env: Any,
    starts: npt.ArrayLike | None = None,
    *,
    distance: str | DistanceFn = DEFAULTS.distance,
    n_components: int = DEFAULTS.n_components,
    n_samples: int = DEFAULTS.n_samples,
    aggregate: str = DEFAULTS.aggregate,
    deterministic: bool = DEFAULTS.deterministic,
    max_steps: int | None = DEFAULTS.max_steps,
    seed: int | None = None,
    n_starts: int | None = None,
    n_spectrum: int = DEFAULTS.n_spectrum,
    solver: str = DEFAULTS.solver,
    method: str = DEFAULTS.method,
    n_landmarks: int | None = DEFAULTS.n_landmarks,
    landmark_method: str = DEFAULTS.landmark_method,
    graded: str | DistanceFn | None = DEFAULTS.graded,
    landmark_draws: int = DEFAULTS.landmark_draws,
    trajectories: Trajectories | None = None,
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
        starts :func:`embedding.protocol.draw_starts` ``(env, n_starts, seed)``, one sample,
        deterministic, the env's step cap). ``seed`` also seeds the choice of landmarks.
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
    trajectories : Trajectories, optional
        This rollout, made already (the level-reading search's): embedded, not rolled out again.

    Returns
    -------
    EmbeddingReport
        With :attr:`EmbeddingReport.measures` (:data:`MEASURES`) and ``timings``.

    Raises
    ------
    ValueError
        An env without the protocol, fewer than two starts, ``n_components >= n``, a bad option
        (the options' defaults and checks: :class:`embedding.settings.MeasurementSettings`).
    """
    t_start = time.perf_counter()
    m = MeasurementSettings(
        distance=distance, n_components=n_components, n_samples=n_samples, aggregate=aggregate,
        deterministic=deterministic, max_steps=max_steps, method=method, n_landmarks=n_landmarks,
        landmark_method=landmark_method, landmark_draws=landmark_draws, n_spectrum=n_spectrum,
        solver=solver, graded=graded)  # fmt: skip
    return _measure(policy, env, starts, m, seed, n_starts, t_start, trajectories)


def _check_given(trajs: Trajectories, starts: npt.ArrayLike | None, n_samples: int) -> None:
    """Raise where ``trajectories`` cannot be the rollouts :func:`evaluate` would make."""
    if not isinstance(trajs, Trajectories):
        raise TypeError(f"trajectories must be a Trajectories; got {type(trajs).__name__}.")
    if trajs.n_samples != n_samples:
        raise ValueError(
            f"trajectories must have n_samples ({n_samples}) samples per start; got "
            f"{trajs.n_samples}."
        )
    if starts is not None and np.shape(starts)[0] != trajs.n_starts:
        raise ValueError(
            f"trajectories must start from the {np.shape(starts)[0]} starts given; got "
            f"{trajs.n_starts}."
        )


def _measure(
    policy: Policy,
    env: Any,
    starts: npt.ArrayLike | None,
    m: MeasurementSettings,
    seed: int | None,
    n_starts: int | None,
    t_start: float,
    given: Trajectories | None = None,
) -> EmbeddingReport:
    """:func:`evaluate` once its settings are checked: roll out, embed, add the policy's quality.

    The rollout checks the env (the protocol); ``given`` rollouts are embedded as they are.
    """
    timings: dict[str, float] = {}
    if given is None:
        trajs = _rollout_head(
            policy, env, starts, timings, m.n_components, n_samples=m.n_samples,
            deterministic=m.deterministic, max_steps=m.max_steps, seed=seed, n_starts=n_starts,
        )  # fmt: skip
    else:
        _check_given(given, starts, m.n_samples)
        _check_count(given.n_starts, m.n_components)
        trajs, timings["rollout"] = given, 0.0
    report, used = _embed(trajs, m, seed, timings)
    return _finish(report, policy_quality(used, env), trajs, t_start)


def _embed(
    trajs: Trajectories, m: MeasurementSettings, seed: int | None, timings: dict[str, float]
) -> tuple[EmbeddingReport, Trajectories]:
    """:func:`evaluate`'s MDS (``m.method``; ``"auto"`` by size); the report and what it embeds."""
    auto = m.method == "auto" and m.landmark_ok and trajs.n_starts > LANDMARK_ABOVE
    if m.method == "landmark" or auto:
        return _embed_by_landmarks(trajs, m, seed, auto, timings)
    return _embed_all_pairs(trajs, m, timings)


def _embed_by_landmarks(
    trajs: Trajectories,
    m: MeasurementSettings,
    seed: int | None,
    auto: bool,
    timings: dict[str, float],
) -> tuple[EmbeddingReport, Trajectories]:
    """``method="landmark"``: landmark MDS of the best samples; the report and what it embeds."""
    used = trajs.best()
    report = embed_sequences(
        used.sequences(0),
        trajs.starts,
        method=f"sensorimotor:{m.label}",
        distance=str(m.distance),
        n_components=m.n_components,
        n_spectrum=m.n_spectrum,
        n_landmarks=m.n_landmarks,
        landmark_method=m.landmark_method,
        seed=seed,
        timings=timings,
        landmark_draws=m.landmark_draws,
    )
    _say_landmarks(report, auto, m.landmark_method)
    reached = np.asarray(used.reached.all(axis=1), dtype=bool)
    report.measures = compute_measures(
        MeasureInput(report, reached, None, m.distance, m.n_components, m.solver, None)
    )
    return report, used


def _embed_all_pairs(
    trajs: Trajectories, m: MeasurementSettings, timings: dict[str, float]
) -> tuple[EmbeddingReport, Trajectories]:
    """``method="full"``: all-pairs distances and classical MDS; the report and what it embeds."""
    t0 = time.perf_counter()
    used = trajs.best() if m.aggregate == "best" else trajs
    # A start counts as reached when its embedded trajectory did: the best sample, or every
    # sample whose distances are averaged.
    reached: npt.NDArray[np.bool_] = np.asarray(used.reached.all(axis=1), dtype=bool)
    sequences = [used.sequences(s) for s in range(used.n_samples)]
    d = np.mean(
        [trajectory_distances(seqs, distance=m.distance, reached=reached) for seqs in sequences],
        axis=0,
    )
    timings["distances"] = time.perf_counter() - t0
    report = embed_distances(
        d,
        trajs.starts,
        method=f"sensorimotor:{m.label}",
        n_components=m.n_components,
        n_spectrum=m.n_spectrum,
        solver=m.solver,
        timings=timings,
    )
    with timed(timings, "measures"):
        report.measures = compute_measures(
            MeasureInput(report, reached, sequences, m.distance, m.n_components, m.solver, m.graded)
        )
    return report, used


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
