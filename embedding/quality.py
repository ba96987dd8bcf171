"""What the rollouts say of the policy, and the head and tail both evaluations share.

:func:`policy_quality` gives the success rate, mean length, mean score and optimality (SPL) of
rollouts, with the warnings a reader of them needs. :func:`embedding.pipeline.evaluate` and
:func:`embedding.ballistic.evaluate_ballistic` both roll out through :func:`_rollout_head`
(timed, with the count of starts checked) and end with :func:`_finish` (the quality and the
trajectories into the report).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed._timing import timed
from smembed.embedding.protocol import Policy
from smembed.embedding.report import EmbeddingReport
from smembed.embedding.rollouts import Trajectories, rollout

__all__ = ["AGGREGATES", "policy_quality"]

#: ``aggregate=`` of :func:`embedding.pipeline.evaluate` and
#: :func:`embedding.ballistic.evaluate_ballistic`: how the samples of a start are combined.
AGGREGATES = ("best", "mean")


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
