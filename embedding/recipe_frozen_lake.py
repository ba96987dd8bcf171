"""The FrozenLake recipe: gymnasium's ``FrozenLake-v1``, not slippery, made measurable.

:mod:`embedding.recipes` registers it as ``SensorimotorFrozenLake-v1`` and says what it sets.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import scipy.sparse
import scipy.sparse.csgraph

from smembed.embedding.adapter import SensorimotorAdapter

__all__ = ["frozen_lake"]

#: FrozenLake's actions: left, down, right, up, as (d_row, d_col).
LAKE_MOVES = np.array([(0, -1), (1, 0), (0, 1), (-1, 0)], dtype=np.float64)


def frozen_lake(**kwargs: Any) -> SensorimotorAdapter:
    """``FrozenLake-v1`` (not slippery) with the sensorimotor protocol.

    Parameters
    ----------
    **kwargs
        Passed to ``gym.make("FrozenLake-v1", ...)`` (``map_name``, ``desc``, ``render_mode``);
        ``is_slippery`` must stay False: the motor vector of a slippery move is not the move.

    Returns
    -------
    SensorimotorAdapter
    """
    if kwargs.get("is_slippery", False):
        raise ValueError("is_slippery must be False for SensorimotorFrozenLake-v1; got True.")
    kwargs["is_slippery"] = False
    lake = gym.make("FrozenLake-v1", **kwargs)
    desc = lake.unwrapped.desc  # type: ignore[attr-defined]
    nrow, ncol = desc.shape
    goal = np.argwhere(desc == b"G")
    frozen = np.argwhere((desc == b"F") | (desc == b"S")).astype(np.float64)
    # Shortest paths to the goal over the frozen cells (holes end the episode).
    free = desc != b"H"
    rows, cols = [], []
    for r, c in np.argwhere(free):
        for dr, dc in LAKE_MOVES.astype(int):
            q = (min(max(r + dr, 0), nrow - 1), min(max(c + dc, 0), ncol - 1))
            if free[q] and q != (r, c):
                rows.append(r * ncol + c)
                cols.append(q[0] * ncol + q[1])
    graph = scipy.sparse.csr_matrix(
        (np.ones(len(rows)), (rows, cols)), shape=(nrow * ncol, nrow * ncol)
    )
    to_goal = scipy.sparse.csgraph.shortest_path(
        graph, indices=[int(g[0] * ncol + g[1]) for g in goal], directed=True, unweighted=True
    ).min(axis=0)  # edges are symmetric, so the distance from the goal is the distance to it

    def set_start(e: Any, pose: npt.NDArray[np.float64]) -> int:
        r, c = int(pose[0]), int(pose[1])
        if not (0 <= r < nrow and 0 <= c < ncol):
            raise ValueError(
                f"start must be a cell (row, col) of the {nrow}x{ncol} lake; got {pose}."
            )
        e.unwrapped.s = r * ncol + c
        return int(e.unwrapped.s)

    def shortest(starts: npt.ArrayLike) -> npt.NDArray[np.int64]:
        s = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
        return to_goal[s[:, 0] * ncol + s[:, 1]].astype(np.int64)

    return SensorimotorAdapter(
        lake,
        pose=lambda e: divmod(int(e.unwrapped.s), ncol),
        set_start=set_start,
        motor_vectors=lambda a: LAKE_MOVES[np.asarray(a, dtype=np.int64)],
        evaluation_starts=lambda n, rng: frozen,
        is_success=lambda e, obs, reward, terminated, info: desc.flat[int(e.unwrapped.s)] == b"G",
        shortest_path_lengths=shortest,
    )
