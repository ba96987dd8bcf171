"""GridWorld-v0: the paper's first domain, a deterministic grid with one goal cell."""

from __future__ import annotations

import copy
from collections.abc import Sequence
from enum import IntEnum
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from smembed._checks import Int, OneOf, ParameterError, check
from smembed.envs.layouts import bfs_distances, parse_layout, transitions


class Action(IntEnum):
    """GridWorld actions; the first four are the default action set."""

    NORTH = 0
    EAST = 1
    SOUTH = 2
    WEST = 3
    NORTH_EAST = 4
    SOUTH_EAST = 5
    SOUTH_WEST = 6
    NORTH_WEST = 7


#: ``(d_row, d_col)`` of each :class:`Action`; row 0 is north.
MOVES = np.array(
    [(-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1)], dtype=np.int64
)

_COLORS = {
    "free": (255, 255, 255),
    "wall": (60, 60, 60),
    "goal": (60, 180, 75),
    "agent": (220, 40, 40),
    "grid": (200, 200, 200),
}


class GridWorldEnv(gym.Env[Any, np.int64]):
    """A deterministic grid world with one goal cell.

    ## Description
    The agent moves on a grid of free cells and walls until it reaches the goal cell ``G``. It is
    the GRIDWORLD domain of Stober, Miikkulainen & Kuipers, "Learning Geometry from Sensorimotor
    Experience" (ICDL 2011): the observation says nothing about coordinates, so any geometry an
    agent ends up knowing comes from how it acts. Layouts are lists of strings (``#`` wall,
    ``.`` free, ``G`` goal); named layouts are in :data:`envs.layouts.LAYOUTS` (``open``,
    ``open-center``, ``barrier``, ``four-rooms``, ``u-maze``). The grid's border is a wall.

    ## Action Space
    ``Discrete(4)``: 0 north, 1 east, 2 south, 3 west (see :class:`Action`). With
    ``n_actions=8``, ``Discrete(8)`` adds 4 north-east, 5 south-east, 6 south-west, 7 north-west.
    A move into a wall or off the grid leaves the agent where it is and still costs a step; a
    diagonal move is blocked only by a wall on its target cell. The motor vector of an action is
    its commanded ``(d_row, d_col)`` displacement (:meth:`motor_vectors`; diagonals have length
    sqrt 2), whether or not the move was blocked.

    ## Observation Space
    ``obs_type="index"`` (default): ``Discrete(n_states)``, the index of the agent's free cell in
    row-major order (the goal is a state too). ``obs_type="onehot"``: ``Box(0, 1, (n_states,),
    float32)`` with a single 1. Neither tells the agent where the cell is.

    ## Starting State
    Uniform over the free cells other than the goal, drawn from ``self.np_random``;
    ``reset(options={"start": (row, col)})`` starts at a given free cell (the goal included:
    ``info["is_success"]`` is then True at once); a wall, an off-grid or a non-integer pose
    raises ``ValueError``.

    ## Rewards
    1 for the step that reaches the goal, 0 otherwise. With discount ``gamma`` a path of ``n``
    steps returns ``gamma ** (n - 1)``; the trajectory *score* the embedding reports uses
    ``score_discount = 0.9`` (the discount of the paper's author's GridWorld code).

    ## Episode End
    Terminates on reaching the goal (``info["is_success"] = True``). Truncates after
    ``max_episode_steps`` (100 when made with ``gym.make``; pass ``max_episode_steps=`` to change).

    ## Information
    ``reset`` and ``step`` return ``info`` with ``"pose"`` (a new float64 array ``[row, col]``
    of the agent's cell; for evaluation only, never part of the observation) and
    ``"is_success"`` (bool, True exactly when the agent is on the goal).

    ## Arguments
    ```python
    import gymnasium as gym
    env = gym.make("smembed.envs:GridWorld-v0", layout="barrier", n_actions=8, obs_type="onehot",
                   render_mode="rgb_array", max_episode_steps=200)
    ```
    ``layout``: a name or a list of strings. ``n_actions``: 4 or 8. ``obs_type``: ``"index"`` or
    ``"onehot"``. ``render_mode``: ``"ansi"`` or ``"rgb_array"``. ``cell_size``: pixels per cell
    in ``rgb_array`` frames.

    ## Version History
    * v0: initial version.

    Sensorimotor protocol (what :mod:`embedding` uses): ``info["pose"]``, ``reset`` with
    ``options["start"]``, :meth:`motor_vectors`, :meth:`evaluation_starts`, ``score_discount``,
    and :meth:`shortest_path_lengths` for policy optimality.
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 8}  # noqa: RUF012
    score_discount: float = 0.9

    def __init__(
        self,
        layout: str | Sequence[str] = "open",
        n_actions: int = 4,
        obs_type: str = "index",
        render_mode: str | None = None,
        cell_size: int = 24,
    ) -> None:
        check("n_actions", n_actions, OneOf((4, 8)))
        check("obs_type", obs_type, OneOf(("index", "onehot")))
        check("render_mode", render_mode, OneOf((*self.metadata["render_modes"], None)))
        check("cell_size", cell_size, Int(low=4))
        self.n_actions = n_actions
        self.obs_type = obs_type
        self.render_mode = render_mode
        self.cell_size = cell_size
        self.motor_table: npt.NDArray[np.float64] = MOVES[:n_actions].astype(np.float64)
        self.motor_table.flags.writeable = False

        self.free, self.goal = parse_layout(layout, MOVES[:n_actions])
        cells, next_state = transitions(self.free, MOVES[:n_actions])
        self.cells: npt.NDArray[np.int64] = cells
        self.n_states = len(cells)
        self.next_state: npt.NDArray[np.int64] = next_state
        self._index = np.full(self.free.shape, -1, dtype=np.int64)
        self._index[cells[:, 0], cells[:, 1]] = np.arange(self.n_states)
        self.goal_state = int(self._index[self.goal])
        self.distance_to_goal: npt.NDArray[np.int64] = bfs_distances(next_state, self.goal_state)

        # Hot-path tables as Python objects: a step is two list look-ups.
        self._next: list[list[int]] = next_state.tolist()
        self._poses: list[tuple[float, float]] = [(float(r), float(c)) for r, c in cells]
        if obs_type == "onehot":
            self.observation_space: spaces.Space[Any] = spaces.Box(
                0.0, 1.0, (self.n_states,), np.float32
            )
        else:
            self.observation_space = spaces.Discrete(self.n_states)
        self.action_space = spaces.Discrete(n_actions)
        self._starts = np.array([s for s in range(self.n_states) if s != self.goal_state])
        self.state = int(self._starts[0])
        for table in (self.free, self.cells, self.next_state, self._index, self.distance_to_goal):
            table.flags.writeable = False  # shared by deep copies (see __deepcopy__)

    def __deepcopy__(self, memo: dict[int, Any]) -> GridWorldEnv:
        """Copy the episode state and generators; share the read-only layout tables.

        Rollouts make one copy per start; copying the tables each time cost more than the
        rollout itself.
        """
        new = copy.copy(self)
        memo[id(self)] = new
        for name in ("_np_random", "action_space", "observation_space"):
            setattr(new, name, copy.deepcopy(getattr(self, name), memo))
        return new

    def _observe(self, s: int) -> Any:
        # Fresh objects on every call: users may keep and modify what they are given.
        if self.obs_type == "index":
            return s
        obs = np.zeros(self.n_states, dtype=np.float32)
        obs[s] = 1.0
        return obs

    # -- gymnasium API -------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start a new episode at a random non-goal cell, or at ``options["start"]``."""
        super().reset(seed=seed)
        start = None if options is None else options.get("start")
        if start is None:
            self.state = int(self._starts[self.np_random.integers(len(self._starts))])
        else:
            self.state = self.state_of(start)
        s = self.state
        info = {"pose": np.array(self._poses[s]), "is_success": s == self.goal_state}
        return self._observe(s), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Move one cell (or stay, when blocked); reaching the goal ends the episode.

        Raises
        ------
        ValueError
            ``action`` is not in ``action_space`` (gymnasium's ``contains``: an int or an integer
            array of shape (), in range; ``-1`` is not "the last action").
        """
        if not (type(action) is int and 0 <= action < self.n_actions):  # fast path first
            if not self.action_space.contains(action):
                raise ParameterError("action", f"an int in [0, {self.n_actions - 1}]", action)
            action = int(action)
        s = self._next[self.state][action]
        self.state = s
        done = s == self.goal_state
        return (
            self._observe(s),
            1.0 if done else 0.0,
            done,
            False,
            {"pose": np.array(self._poses[s]), "is_success": done},
        )

    # -- batch protocol (embedding.protocol): many agents at once, no copies --------------------
    def _observe_batch(self, states: npt.NDArray[np.int64]) -> npt.NDArray[Any]:
        if self.obs_type == "index":
            return states.copy()
        obs = np.zeros((len(states), self.n_states), dtype=np.float32)
        obs[np.arange(len(states)), states] = 1.0
        return obs

    def reset_batch(
        self, starts: npt.ArrayLike
    ) -> tuple[npt.NDArray[Any], npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
        """``reset(options={"start": s})`` for every ``s`` of ``starts`` at once.

        Parameters
        ----------
        starts : array-like of shape (n, 2)
            ``(row, col)`` of free cells.

        Returns
        -------
        observations : ndarray of shape (n,) or (n, n_states)
        poses : ndarray of shape (n, 2)
            ``info["pose"]`` of each reset.
        success : ndarray of bool, shape (n,)
            ``info["is_success"]``.
        """
        p = np.asarray(starts, dtype=np.float64).reshape(-1, 2)
        states = np.array([self.state_of(x) for x in p], dtype=np.int64)
        return (
            self._observe_batch(states),
            self.cells[states].astype(np.float64),
            states == (self.goal_state),
        )

    def step_batch(
        self, poses: npt.ArrayLike, actions: npt.ArrayLike, elapsed: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[Any],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
    ]:
        """:meth:`step` for many agents at once, each given by its pose.

        Parameters
        ----------
        poses : array-like of shape (n, 2)
            ``(row, col)`` of each agent (as ``info["pose"]`` gave it).
        actions : array-like of int, shape (n,)
        elapsed : array-like of int, shape (n,)
            Steps each agent has taken (unused: the time limit is the wrapper's).

        Returns
        -------
        observations, poses, rewards, terminated, truncated, success
            Arrays of length ``n``: what ``step`` returns from each agent's state, with
            ``info["pose"]`` and ``info["is_success"]`` as ``poses`` and ``success``.
        """
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 2).astype(np.int64)
        a = np.asarray(actions).reshape(-1)
        if a.size and (a.min() < 0 or a.max() >= self.n_actions):
            raise ValueError(
                f"actions must be in 0..{self.n_actions - 1}; got values {a.min()}..{a.max()}."
            )
        states = self.next_state[self._index[p[:, 0], p[:, 1]], a.astype(np.int64)]
        done = states == self.goal_state
        no = np.zeros(len(states), dtype=bool)
        return (
            self._observe_batch(states),
            self.cells[states].astype(np.float64),
            done.astype(np.float64),
            done,
            no,
            done.copy(),
        )

    def render(self) -> str | npt.NDArray[np.uint8] | None:
        """``"ansi"``: text (``#`` wall, ``G`` goal, ``A`` agent); ``"rgb_array"``: an image."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to make.")
            return None
        agent = tuple(self.cells[self.state])
        if self.render_mode == "ansi":
            return self._render_ansi(agent)
        return self._render_rgb(agent)

    def _render_ansi(self, agent: tuple[int, int]) -> str:
        lines = []
        for r in range(self.free.shape[0]):
            row = []
            for c in range(self.free.shape[1]):
                if (r, c) == agent:
                    row.append("A")
                elif (r, c) == self.goal:
                    row.append("G")
                else:
                    row.append("." if self.free[r, c] else "#")
            lines.append("".join(row))
        return "\n".join(lines) + "\n"

    def _render_rgb(self, agent: tuple[int, int]) -> npt.NDArray[np.uint8]:
        import cv2

        k = self.cell_size
        tile = np.where(self.free[..., None], _COLORS["free"], _COLORS["wall"]).astype(np.uint8)
        tile[self.goal] = _COLORS["goal"]
        img = np.ascontiguousarray(np.repeat(np.repeat(tile, k, axis=0), k, axis=1))
        img[::k, :] = np.where(img[::k, :] == _COLORS["free"], _COLORS["grid"], img[::k, :])
        img[:, ::k] = np.where(img[:, ::k] == _COLORS["free"], _COLORS["grid"], img[:, ::k])
        centre = (int(agent[1] * k + k // 2), int(agent[0] * k + k // 2))
        cv2.circle(img, centre, max(2, k // 3), _COLORS["agent"], -1, lineType=cv2.LINE_AA)
        return img

    # -- sensorimotor protocol -----------------------------------------------------------------
    def state_of(self, pose: Any) -> int:
        """State index of a ``(row, col)`` pose; raises ``ValueError`` for walls and off-grid."""
        p = np.asarray(pose, dtype=np.float64)
        if p.shape != (2,) or not np.all(np.isfinite(p)) or not np.all(p == np.round(p)):
            raise ValueError(f"start must be an integer (row, col) pair; got {pose!r}.")
        r, c = int(p[0]), int(p[1])
        n_rows, n_cols = self.free.shape
        if not (0 <= r < n_rows and 0 <= c < n_cols):
            raise ValueError(
                f"start must lie on the grid, rows 0..{n_rows - 1} and columns 0..{n_cols - 1}; "
                f"got {pose!r}."
            )
        if not self.free[r, c]:
            raise ValueError(f"start must be a free cell; (row {r}, column {c}) is a wall.")
        return int(self._index[r, c])

    def motor_vectors(self, actions: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Commanded displacement of each action.

        Parameters
        ----------
        actions : array-like of int, shape (n,)

        Returns
        -------
        ndarray of shape (n, 2)
            ``(d_row, d_col)`` of each action.
        """
        a = np.asarray(actions).reshape(-1)
        if a.size and (a.min() < 0 or a.max() >= self.n_actions):
            raise ValueError(
                f"actions must be in 0..{self.n_actions - 1}; got values {a.min()}..{a.max()}."
            )
        return self.motor_table[a.astype(np.int64)]

    def evaluation_starts(
        self, n: int | None = None, rng: np.random.Generator | None = None
    ) -> npt.NDArray[np.float64]:
        """Default start poses: every free non-goal cell, row-major (or ``n`` of them at random).

        Parameters
        ----------
        n : int, optional
            Sample ``n`` distinct cells without replacement instead of returning all.
        rng : numpy.random.Generator, optional
            Generator for the sample; defaults to the env's ``np_random``.

        Returns
        -------
        ndarray of shape (n_starts, 2)
            ``(row, col)`` poses as floats.
        """
        poses = self.cells[self._starts].astype(np.float64)
        if n is None:
            return poses
        check("n", n, Int(1, len(poses)))
        rng = self.np_random if rng is None else rng
        return poses[np.sort(rng.choice(len(poses), size=int(n), replace=False))]

    def shortest_path_lengths(self, starts: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Fewest steps from each start pose to the goal (breadth-first search).

        Parameters
        ----------
        starts : array-like of shape (n, 2)
            ``(row, col)`` poses.

        Returns
        -------
        ndarray of int, shape (n,)
        """
        p = np.asarray(starts, dtype=np.float64).reshape(-1, 2)
        return self.distance_to_goal[[self.state_of(x) for x in p]]
