"""Named GridWorld layouts and their validation.

A layout is a list of equal-length strings: ``#`` wall, ``.`` free, ``G`` goal (exactly one).
The grid's border counts as a wall, so layouts need no frame of ``#``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from smembed._checks import ParameterError

WALL, FREE, GOAL = "#", ".", "G"

#: Named layouts. Row 0 is the top (north) row; poses are ``(row, col)``.
LAYOUTS: dict[str, tuple[str, ...]] = {
    # 10 x 10, no walls, goal in the top-left corner.
    "open": (
        "G.........",
        "..........",
        "..........",
        "..........",
        "..........",
        "..........",
        "..........",
        "..........",
        "..........",
        "..........",
    ),
    # 10 x 10, goal in the middle: four quadrants reach it from four sides.
    "open-center": (
        "..........",
        "..........",
        "..........",
        "..........",
        "....G.....",
        "..........",
        "..........",
        "..........",
        "..........",
        "..........",
    ),
    # The situation of the paper's Figure 2: a wall separates cells that are adjacent in the
    # world (rows 3 and 5 in columns 0..7), and the goal sits above it, so every start below the
    # wall walks around its open end on the right.
    "barrier": (
        "G.........",
        "..........",
        "..........",
        "..........",
        "########..",
        "..........",
        "..........",
        "..........",
        "..........",
        "..........",
    ),
    # Sutton, Precup & Singh (1999): four rooms joined by four doorways (the 11 x 11 interior).
    "four-rooms": (
        ".....#.....",
        ".....#.....",
        "...........",
        ".....#.....",
        ".....#.....",
        "#.####.....",
        ".....###.##",
        ".....#.....",
        ".....#...G.",
        "...........",
        ".....#.....",
    ),
    # Corridors joined at one end: five dead-end corridors hang from the top row, the goal at its
    # west end. Every start has a unique shortest path (north up its corridor, then west), and
    # starts whose paths differ only in run lengths (N^r W^c) alias each other under DTW.
    "corridors": (
        "G.........",
        ".#.#.#.#.#",
        ".#.#.#.#.#",
        ".#.#.#.#.#",
        ".#.#.#.#.#",
        ".#.#.#.#.#",
        ".#.#.#.#.#",
        ".#.#.#.#.#",
        ".#.#.#.#.#",
        ".#.#.#.#.#",
    ),
    # A U-shaped corridor: the goal is at the end of one arm, starts in the other arm are close
    # in the world but far along any path.
    "u-maze": (
        "G...#.....",
        "....#.....",
        "....#.....",
        "....#.....",
        "....#.....",
        "....#.....",
        "....#.....",
        "..........",
        "..........",
        "..........",
    ),
}


def parse_layout(
    layout: str | Sequence[str], moves: npt.NDArray[np.int64]
) -> tuple[npt.NDArray[np.bool_], tuple[int, int]]:
    """Validate a layout and return its free-cell mask and goal cell.

    Parameters
    ----------
    layout : str or sequence of str
        A name from :data:`LAYOUTS` or the rows of a layout.
    moves : ndarray of shape (n_actions, 2)
        The ``(d_row, d_col)`` of each action; every free cell must reach the goal with them.

    Returns
    -------
    free : ndarray of bool, shape (n_rows, n_cols)
        True on free cells, the goal included.
    goal : tuple of int
        ``(row, col)`` of the goal.

    Raises
    ------
    ValueError
        Unknown name (lists the known ones), empty or ragged rows, an unknown character, no goal
        or more than one, or free cells that cannot reach the goal (names them).
    """
    grid = _layout_grid(layout)
    goals = np.argwhere(grid == GOAL)
    if len(goals) != 1:
        where = ", ".join(f"(row {r}, column {c})" for r, c in goals)
        raise ValueError(
            f"layout must have exactly one goal {GOAL!r}; found {len(goals)}"
            + (f" at {where}." if len(goals) else ".")
        )
    free = grid != WALL
    goal = (int(goals[0, 0]), int(goals[0, 1]))
    if free.sum() < 2:
        rows = ["".join(r) for r in grid]
        raise ValueError(f"layout must have a free cell besides the goal (a start); got {rows!r}.")
    cells, next_state = transitions(free, moves)
    goal_state = int(np.flatnonzero((cells == goal).all(axis=1))[0])
    unreachable = cells[bfs_distances(next_state, goal_state) < 0]
    if len(unreachable):
        where = ", ".join(f"(row {r}, column {c})" for r, c in unreachable[:5])
        more = f" and {len(unreachable) - 5} more" if len(unreachable) > 5 else ""
        raise ValueError(
            f"every free cell must be able to reach the goal; {len(unreachable)} cannot: "
            f"{where}{more}."
        )
    return free, goal


def _layout_grid(layout: str | Sequence[str]) -> npt.NDArray[np.str_]:
    """Return the layout's characters, shape (n_rows, n_cols), checked cell by cell."""
    if isinstance(layout, str):
        if layout not in LAYOUTS:
            raise ValueError(
                f"layout must be one of {sorted(LAYOUTS)} or a list of strings; got {layout!r}."
            )
        rows: Sequence[str] = LAYOUTS[layout]
    elif isinstance(layout, (list, tuple)) and layout and all(isinstance(r, str) for r in layout):
        rows = list(layout)
    else:
        raise ParameterError(
            "layout", f"one of {sorted(LAYOUTS)} or a non-empty list of strings", layout
        )
    width = len(rows[0])
    if width == 0:
        raise ValueError("layout row 0 is empty; rows must have at least one cell.")
    for i, row in enumerate(rows):
        if len(row) != width:
            raise ValueError(
                f"layout rows must all have the same length; row {i} has {len(row)} "
                f"characters, row 0 has {width}."
            )
        for j, ch in enumerate(row):
            if ch not in (WALL, FREE, GOAL):
                raise ValueError(
                    f"layout has unknown character {ch!r} at row {i}, column {j}; "
                    f"use {WALL!r} (wall), {FREE!r} (free) or {GOAL!r} (goal)."
                )
    return np.array([list(r) for r in rows])


def transitions(
    free: npt.NDArray[np.bool_], moves: npt.NDArray[np.int64]
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Index the free cells and tabulate where each move leads.

    Returns
    -------
    cells : ndarray of shape (n_states, 2)
        ``(row, col)`` of each free cell, in row-major order (the state index).
    next_state : ndarray of shape (n_states, n_actions)
        The state a move leads to; a move into a wall or off the grid stays put.
    """
    cells = np.argwhere(free)
    index = np.full(free.shape, -1, dtype=np.int64)
    index[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
    target = cells[:, None, :] + moves[None, :, :]
    inside = (
        (target[..., 0] >= 0)
        & (target[..., 0] < free.shape[0])
        & (target[..., 1] >= 0)
        & (target[..., 1] < free.shape[1])
    )
    r = np.where(inside, target[..., 0], 0)
    c = np.where(inside, target[..., 1], 0)
    dest = np.where(inside, index[r, c], -1)
    stay = np.broadcast_to(np.arange(len(cells))[:, None], dest.shape)
    return cells, np.where(dest >= 0, dest, stay)


def bfs_distances(next_state: npt.NDArray[np.int64], goal_state: int) -> npt.NDArray[np.int64]:
    """Fewest moves from every state to ``goal_state`` (-1 where it cannot be reached).

    Breadth-first search by :func:`scipy.sparse.csgraph.shortest_path` on the reversed
    transition graph, so it holds for any deterministic transition table.
    """
    n_states, n_actions = next_state.shape
    src = np.repeat(np.arange(n_states), n_actions)
    graph = csr_matrix((np.ones(src.size), (next_state.ravel(), src)), shape=(n_states, n_states))
    dist = shortest_path(graph, directed=True, unweighted=True, indices=goal_state)
    return np.where(np.isfinite(dist), dist, -1).astype(np.int64)
