"""PointMaze worlds of the reproductions: ``--layout``'s named mazes and made-up ``maze_map`` files.

:func:`resolve_maze` turns ``--layout`` into a :class:`Maze` (a recipe id and the ``gym.make``
keyword arguments that set it); ``beyond-maze`` runs on it and the command line checks the flag
with it before anything trains, as :func:`benchmarks.reproduce._grid.resolve_layout` does for
the grid experiments.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: ``--layout`` names: gymnasium-robotics' mazes, by the recipe ids.
MAZES = {"umaze": "SensorimotorPointMaze-UMaze-v3", "medium": "SensorimotorPointMaze-Medium-v3"}
DEFAULT_MAZE = "umaze"
#: A made-up maze is a ``maze_map`` of this id (its hyperparameter entries train the learners).
CUSTOM_ID = MAZES["umaze"]
#: A made-up maze's step limit per cell of its longest shortest path to the goal (the oracle
#: takes about 20 steps per cell), at least :data:`MIN_TIME_LIMIT` (the UMaze's).
STEPS_PER_CELL = 50
MIN_TIME_LIMIT = 300


@dataclass(frozen=True)
class Maze:
    """The maze measured: a recipe id and the ``gym.make`` keyword arguments that set it."""

    name: str
    """``umaze``, ``medium`` or a layout file's stem (the results folder's suffix)."""
    env_id: str
    """The recipe id that ``gym.make`` and the hyperparameter files know."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """A made-up maze's ``maze_map``, ``goal_cell`` and ``time_limit``; empty for a named one."""

    @property
    def label(self) -> str:
        """How titles, summaries and CSVs name the world."""
        if not self.env_kwargs:
            return self.env_id
        rows, cols = np.shape(self.env_kwargs["maze_map"])
        return f"{self.name}: a made-up {rows}x{cols} maze_map of {self.env_id}"

    def make(self) -> Any:
        """``gym.make`` the recipe on this maze."""
        import gymnasium as gym

        from smembed.embedding import recipes  # noqa: F401  (registers the ids)

        return gym.make(self.env_id, **self.env_kwargs)


def resolve_maze(spec: str | None) -> Maze:
    """Resolve ``--layout``: ``umaze`` (None), ``medium``, or the path of a file of rows.

    A file holds one row per line (``#`` wall, ``.`` free, ``G`` goal; blank lines ignored),
    checked by :func:`envs.layouts.parse_layout` with the 4 moves between cells (one goal, known
    characters, a start besides the goal, every free cell connected to the goal). Walls become 1
    and free cells 0 of gymnasium-robotics' ``maze_map``, framed by a wall border unless the
    rows' outer ring is all wall; the ``G`` is the recipe's ``goal_cell``.

    Raises
    ------
    ValueError
        Naming ``--layout``, what it must be and what it got.
    """
    from smembed.benchmarks.reproduce._grid import resolve_layout
    from smembed.envs.grid_world import MOVES
    from smembed.envs.layouts import bfs_distances, parse_layout, transitions

    text = DEFAULT_MAZE if spec is None else str(spec)
    if text in MAZES:
        return Maze(text, MAZES[text])
    if not Path(text).is_file():
        raise ValueError(
            f"--layout must be one of {sorted(MAZES)} or the path of a file of rows "
            f"('#' wall, '.' free, 'G' goal) for beyond-maze; got {text!r}."
        )
    name, rows = resolve_layout(text)  # checked there; its errors name --layout
    free, goal = parse_layout(list(rows), MOVES[:4])
    walls = ~free
    framed = walls[0].all() and walls[-1].all() and walls[:, 0].all() and walls[:, -1].all()
    if not framed:
        walls = np.pad(walls, 1, constant_values=True)
        goal = (goal[0] + 1, goal[1] + 1)
    cells, next_state = transitions(~walls, MOVES[:4])
    goal_state = int(np.flatnonzero((cells == goal).all(axis=1))[0])
    longest = int(bfs_distances(next_state, goal_state).max())
    return Maze(
        name,
        CUSTOM_ID,
        {
            "maze_map": walls.astype(int).tolist(),
            "goal_cell": goal,
            "time_limit": max(MIN_TIME_LIMIT, STEPS_PER_CELL * (longest + 1)),
        },
    )
