"""What a rollout returns: :class:`Trajectories`, per start and sample, and their sequences.

:func:`embedding.rollouts.rollout` fills them; the embedding reads them.

The sequence handed to trajectory distances
-------------------------------------------
:meth:`Trajectories.sequences` returns, per trajectory, the motor vectors of the actions taken
followed by **one zero motor vector**: the agent standing still where its rollout ends (at the
goal, unless flagged). So a start on the goal has the sequence ``[0]``, and DTW between it and any
other trajectory is that trajectory's motor path length (the sum of its motor-vector norms); no
sequence is empty. Every distance of :mod:`embedding.distances` receives sequences in this form.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["Trajectories"]


@dataclass(frozen=True)
class Trajectories:
    """Rollouts of one policy from ``n_starts`` start poses, ``n_samples`` times each.

    Per-trajectory lists are indexed ``[start][sample]``; per-trajectory scalars are arrays of
    shape ``(n_starts, n_samples)``.

    Attributes
    ----------
    starts : ndarray of shape (n_starts, d_pose)
        The ground-truth pose of each start, as the env reported it in ``reset``'s
        ``info["pose"]`` (sample 0).
    actions : list of list of ndarray
        The actions taken, shape ``(length,)`` (discrete) or ``(length, *action_shape)``.
    motor : list of list of ndarray of shape (length, d_motor)
        ``env.unwrapped.motor_vectors`` of those actions (without the terminal zero; see
        :meth:`sequences`).
    poses : list of list of ndarray of shape (length + 1, d_pose)
        ``info["pose"]`` after ``reset`` and after every step.
    returns, scores : ndarray of shape (n_starts, n_samples)
        Sum of rewards, and ``sum_t score_discount**t * r_t`` (``t`` from 0).
    lengths : ndarray of int, shape (n_starts, n_samples)
        Number of actions taken.
    reached : ndarray of bool, shape (n_starts, n_samples)
        Whether the goal was reached (``info["is_success"]``; at ``reset`` for a start on it).
    score_discount : float
        The env's ``score_discount`` (1.0 when it has none).
    d_motor : int
        Motor-vector dimension.
    terminated : ndarray of bool, shape (n_starts, n_samples), optional
        Whether the episode ended by termination (the goal or another terminal state; not the
        env's truncation or the step cap).
    """

    starts: npt.NDArray[np.float64]
    actions: list[list[npt.NDArray[Any]]]
    motor: list[list[npt.NDArray[np.float64]]]
    poses: list[list[npt.NDArray[np.float64]]]
    returns: npt.NDArray[np.float64]
    scores: npt.NDArray[np.float64]
    lengths: npt.NDArray[np.int64]
    reached: npt.NDArray[np.bool_]
    score_discount: float = 1.0
    d_motor: int = field(default=0)
    terminated: npt.NDArray[np.bool_] | None = None

    @property
    def n_starts(self) -> int:
        """Number of start poses."""
        return int(self.starts.shape[0])

    @property
    def n_samples(self) -> int:
        """Number of trajectories per start."""
        return int(self.lengths.shape[1])

    def sequences(self, sample: int = 0) -> list[npt.NDArray[np.float64]]:
        """Motor-vector sequences of one sample per start, each ending with one zero vector.

        Parameters
        ----------
        sample : int, default=0
            Which sample of every start.

        Returns
        -------
        list of ndarray of shape (length_i + 1, d_motor)
            One per start, in start order (see the module docstring).
        """
        if not 0 <= sample < self.n_samples:
            raise ValueError(f"sample must be in [0, {self.n_samples - 1}]; got {sample!r}.")
        zero = np.zeros((1, self.d_motor))
        return [np.vstack([m[sample], zero]) for m in self.motor]

    def best(self) -> Trajectories:
        """Keep, per start, the sample with the highest score (the paper's epsilon-gradient).

        Ties go to a sample that reached the goal, then to the shortest, then to the first.

        Returns
        -------
        Trajectories
            With ``n_samples == 1``.
        """
        # One lexsort along the samples of every start; it is stable, so equal keys keep the
        # first sample.
        order = np.lexsort((self.lengths, ~self.reached, -self.scores), axis=1)
        return self.select(order[:, 0])

    def select(self, samples: npt.ArrayLike) -> Trajectories:
        """Keep one given sample per start.

        Parameters
        ----------
        samples : array-like of int, shape (n_starts,)

        Returns
        -------
        Trajectories
            With ``n_samples == 1``.
        """
        idx = np.asarray(samples, dtype=np.int64).reshape(-1)
        if idx.shape != (self.n_starts,) or np.any((idx < 0) | (idx >= self.n_samples)):
            raise ValueError(
                f"samples must hold one index in [0, {self.n_samples - 1}] per start "
                f"({self.n_starts}); got {idx!r}."
            )
        rows = np.arange(self.n_starts)
        return Trajectories(
            starts=self.starts,
            actions=[[a[j]] for a, j in zip(self.actions, idx, strict=True)],
            motor=[[m[j]] for m, j in zip(self.motor, idx, strict=True)],
            poses=[[p[j]] for p, j in zip(self.poses, idx, strict=True)],
            returns=self.returns[rows, idx][:, None],
            scores=self.scores[rows, idx][:, None],
            lengths=self.lengths[rows, idx][:, None],
            reached=self.reached[rows, idx][:, None],
            score_discount=self.score_discount,
            d_motor=self.d_motor,
            terminated=None if self.terminated is None else self.terminated[rows, idx][:, None],
        )
