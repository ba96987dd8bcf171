"""The PointMaze recipes: gymnasium-robotics' PointMaze on MuJoCo, made measurable.

:mod:`embedding.recipes` registers ``SensorimotorPointMaze-UMaze-v3`` and
``SensorimotorPointMaze-Medium-v3`` from :func:`point_maze`, which says what is set and why;
gymnasium-robotics and mujoco are the ``maze`` extra, imported when a recipe is made.
:class:`MazeTask` fixes the goal and draws the starts, and copies the env cheaply for the
rollouts (:meth:`MazeTask.__deepcopy__`).
"""

from __future__ import annotations

import copy
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from smembed._checks import Int, check
from smembed.embedding.adapter import SensorimotorAdapter

__all__ = ["POINT_MAZES", "MazeTask", "point_maze"]

#: Recipe id -> (gymnasium-robotics id, goal cell ``(row, col)`` of its map). The goals are D4RL's
#: (maze2d-umaze: the top-left end of the U, so the other end is near in the plane and far
#: around the wall; maze2d-medium: the bottom-right corner).
POINT_MAZES: dict[str, tuple[str, tuple[int, int]]] = {
    "SensorimotorPointMaze-UMaze-v3": ("PointMaze_UMaze-v3", (1, 1)),
    "SensorimotorPointMaze-Medium-v3": ("PointMaze_Medium-v3", (6, 6)),
}
#: Default evaluation starts per free cell of the map (UMaze: 7 cells, 70 starts).
MAZE_STARTS_PER_CELL = 10
#: gymnasium-robotics' goal radius (``maze_v4.MazeEnv.compute_terminated``: within 0.45).
MAZE_GOAL_RADIUS = 0.45
MAZE_EXTRA = (
    "need the maze extra (gymnasium-robotics and mujoco): "
    "pip install 'sensorimotor-embedding[maze]' (in a checkout: pip install -e '.[maze]')"
)


def _import_point_maze(env_id: str) -> Any:
    """Import gymnasium-robotics (registering its ids), or say which extra to install."""
    import contextlib
    import io

    try:
        # gymnasium-robotics 1.4.2 prints a notice about its Adroit hand envs on import (not
        # PointMaze's concern); it would land in every run's log, so it is kept out.
        with contextlib.redirect_stderr(io.StringIO()):
            import gymnasium_robotics
    except ImportError as e:
        raise ImportError(f"the PointMaze recipes ({env_id}) {MAZE_EXTRA}") from e
    gym.register_envs(gymnasium_robotics)
    return gymnasium_robotics


class MazeTask(gym.Wrapper[Any, Any, Any, Any]):
    """Give a gymnasium-robotics PointMaze one goal and uniform starts with zero velocity.

    Every ``reset`` puts the goal at the centre of ``goal_cell`` (no noise: one goal for
    training and every measurement), then the ball at ``options["start"] = (x, y)`` or, without
    it, at a position drawn uniformly over the free area (:meth:`sample_positions`) from the
    env's own generator, which the reset ``seed`` seeds; the velocity is zero. ``info["success"]``
    is the env's own test at that position (``compute_terminated``, which is the success test
    when ``continuing_task`` is False).

    Copies (``copy.deepcopy``, one per rollout) share the MuJoCo model, which the episodes never
    change (the goal is fixed), and copy the simulation state (``mujoco.mj_copyData``): about
    0.5 ms, where gymnasium-robotics' own deepcopy rebuilds the env from its XML (``EzPickle``),
    about 0.3 s.

    Parameters
    ----------
    env : gymnasium.Env
        ``gym.make("PointMaze_...-v3", continuing_task=False)``.
    goal_cell : tuple of int
        ``(row, col)`` of a free cell of the map.
    """

    def __init__(self, env: gym.Env[Any, Any], goal_cell: tuple[int, int]) -> None:
        super().__init__(env)
        maze = env.unwrapped.maze  # type: ignore[attr-defined]
        grid = np.asarray(maze.maze_map, dtype=object)
        self.walls = grid == 1
        row, col = (int(v) for v in goal_cell)
        if not (0 <= row < grid.shape[0] and 0 <= col < grid.shape[1]) or self.walls[row, col]:
            raise ValueError(
                f"goal_cell must be a free cell (row, col) of the {grid.shape[0]}x{grid.shape[1]} "
                f"map; got {tuple(goal_cell)}."
            )
        self.goal_cell = (row, col)
        self.scaling = float(maze.maze_size_scaling)
        self._center = (float(maze.x_map_center), float(maze.y_map_center))
        self.goal = np.asarray(maze.cell_rowcol_to_xy(np.array(self.goal_cell)), dtype=np.float64)
        model = env.unwrapped.point_env.model  # type: ignore[attr-defined]
        #: Starts keep the ball (its radius) clear of the walls.
        self.clearance = float(model.geom_size[model.geom("particle_geom").id, 0])
        self.free = np.argwhere(~self.walls)
        wall_rc = np.argwhere(self.walls)
        self._wall_xy = np.array([maze.cell_rowcol_to_xy(rc) for rc in wall_rc]).reshape(-1, 2)
        self._free_xy = np.array([maze.cell_rowcol_to_xy(rc) for rc in self.free]).reshape(-1, 2)
        #: ``MjData`` of closed copies, for the next copies (shared by the env and its copies).
        self._spare_data: list[Any] = []
        self._is_copy = False
        self.achieved_goal = np.zeros(2)

    def cell_of(self, xy: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """``(row, col)`` of the cell of each position, shape (n, 2).

        gymnasium-robotics' ``Maze.cell_xy_to_rowcol``, on a batch.
        """
        p = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        row = np.floor((self._center[1] - p[:, 1]) / self.scaling)
        col = np.floor((p[:, 0] + self._center[0]) / self.scaling)
        return np.column_stack([row, col]).astype(np.int64)

    def admissible(self, xy: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Whether each position is a start: in a free cell, clear of the walls, off the goal."""
        p = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        rc = self.cell_of(p)
        inside = np.all((rc >= 0) & (rc < np.array(self.walls.shape)), axis=1)
        free = np.zeros(len(p), dtype=bool)
        free[inside] = ~self.walls[rc[inside, 0], rc[inside, 1]]
        # Distance from each position to each wall square (half side scaling / 2).
        gap = np.maximum(np.abs(p[:, None, :] - self._wall_xy[None]) - self.scaling / 2, 0.0)
        clear = np.hypot(gap[..., 0], gap[..., 1]).min(axis=1) >= self.clearance
        off_goal = np.hypot(*(p - self.goal).T) > MAZE_GOAL_RADIUS
        return free & clear & off_goal

    def sample_positions(self, n: int, rng: np.random.Generator) -> npt.NDArray[np.float64]:
        """``n`` positions uniform over the admissible area (:meth:`admissible`), shape (n, 2).

        A free cell uniformly, a point uniformly in it, kept if admissible: the free cells have
        one area, so the kept points are uniform over the free area that the ball can occupy
        (less its goal disk).
        """
        out = np.zeros((0, 2))
        while len(out) < n:
            cells = self._free_xy[rng.integers(len(self._free_xy), size=2 * n)]
            p = cells + rng.uniform(-self.scaling / 2, self.scaling / 2, size=(2 * n, 2))
            out = np.vstack([out, p[self.admissible(p)]])
        return out[:n]

    def place(self, pose: npt.ArrayLike) -> Any:
        """Put the ball at ``pose = (x, y)`` with zero velocity; return the observation there."""
        xy = np.asarray(pose, dtype=np.float64).reshape(-1)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)) or not self._in_free_cell(xy):
            raise ValueError(
                f"start must be a position (x, y) in a free cell of the maze; got {pose!r}."
            )
        maze = self.env.unwrapped
        point = maze.point_env  # type: ignore[attr-defined]
        point.set_state(xy, np.zeros(point.model.nv))
        obs = maze._get_obs(point._get_obs()[0])  # type: ignore[attr-defined]  # the env's own
        self.achieved_goal = obs["achieved_goal"]
        return obs

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the env; keep the observation's ``achieved_goal`` (the adapter's pose)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.achieved_goal = obs["achieved_goal"]
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        """Close the env; a copy hands its ``MjData`` on to the next copy."""
        point = self.env.unwrapped.point_env  # type: ignore[attr-defined]
        data = point.data
        super().close()
        if self._is_copy and data is not None:
            point.data = point.mujoco_renderer.data = None  # a closed copy cannot step
            self._spare_data.append(data)

    def _in_free_cell(self, xy: npt.NDArray[np.float64]) -> bool:
        r, c = self.cell_of(xy)[0]
        return bool(0 <= r < self.walls.shape[0] and 0 <= c < self.walls.shape[1]) and (
            not self.walls[r, c]
        )

    def success(self, obs: Any) -> bool:
        """Apply the env's own success test at ``obs`` (its ``compute_terminated``)."""
        maze = self.env.unwrapped
        return bool(maze.compute_terminated(obs["achieved_goal"], maze.goal, {}))  # type: ignore[attr-defined]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset with the fixed goal; start at ``options["start"]`` or a uniform free position."""
        options = dict(options or {})
        start = options.pop("start", None)
        if options:
            raise ValueError(
                "options may only hold 'start' (the goal is fixed by goal_cell); got "
                f"{sorted(options)}."
            )
        cell = np.array(self.goal_cell)
        _, info = self.env.reset(seed=seed, options={"goal_cell": cell, "reset_cell": cell})
        maze = self.env.unwrapped
        maze.goal = self.goal.copy()  # type: ignore[attr-defined]  # without the env's noise
        maze.update_target_site_pos()  # type: ignore[attr-defined]
        if start is None:
            start = self.sample_positions(1, maze.np_random)[0]
        obs = self.place(start)
        info = dict(info)
        info["success"] = self.success(obs)
        return obs, info

    def __deepcopy__(self, memo: dict[int, Any]) -> MazeTask:
        """Copy the wrappers below as usual, the PointMaze env by :func:`_copy_point_maze`.

        The wrapper's own attributes (the map's geometry, the goal) are read-only: shared.
        """
        base = self.env.unwrapped
        if id(base) not in memo:
            spare = self._spare_data.pop() if self._spare_data else None
            memo[id(base)] = _copy_point_maze(base, memo, spare)
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        new.__dict__.update(self.__dict__)
        new.env = copy.deepcopy(self.env, memo)
        new._is_copy = True
        new.achieved_goal = self.achieved_goal.copy()
        return new


#: What a copy of gymnasium-robotics' PointMaze env (and of its MuJoCo env) owns; the rest
#: (the maze, spaces, constructor arguments, the model) is read-only during episodes and shared.
_OWN = {
    "maze": ("_np_random", "goal", "reset_pos"),
    "point": ("_np_random", "init_qpos", "init_qvel"),
}


def _share_but(obj: Any, own: tuple[str, ...], memo: dict[int, Any]) -> Any:
    """Return a new ``obj`` that shares its attributes, but for deep copies of those in ``own``."""
    new = object.__new__(type(obj))
    memo[id(obj)] = new
    new.__dict__.update(obj.__dict__)
    for k in own:
        if k in obj.__dict__:
            new.__dict__[k] = copy.deepcopy(obj.__dict__[k], memo)
    return new


def _copy_point_maze(base: Any, memo: dict[int, Any], data: Any = None) -> Any:
    """Copy a PointMaze env: its own state and ``MjData`` (the same state), the rest shared.

    ``data``: an ``MjData`` of the same model to copy the state into (a closed copy's), else a
    new one (allocating its arena costs about 1.3 ms, more than the rest of the copy).
    """
    import mujoco

    new = _share_but(base, _OWN["maze"], memo)
    point = base.point_env
    twin = _share_but(point, _OWN["point"], memo)
    twin.data = mujoco.MjData(point.model) if data is None else data
    mujoco.mj_copyData(twin.data, point.model, point.data)
    renderer = copy.copy(point.mujoco_renderer)
    renderer.data, renderer._viewers, renderer.viewer = twin.data, {}, None
    twin.mujoco_renderer = renderer
    new.point_env = twin
    return new


def _maze_task(
    env_id: str,
    goal_cell: tuple[int, int] | None,
    continuing_task: bool,
    reset_target: bool,
    kwargs: dict[str, Any],
    time_limit: int | None = None,
) -> MazeTask:
    """Check :func:`point_maze`'s arguments, make the env and fix its goal."""
    _import_point_maze(env_id)
    for name, value in (("continuing_task", continuing_task), ("reset_target", reset_target)):
        if value is not False:
            raise ValueError(
                f"{name} must be False for the PointMaze recipes (an episode ends at the one "
                f"goal); got {value!r}."
            )
    if goal_cell is None:
        goal_cell = dict(POINT_MAZES.values()).get(env_id)
    time_limit = check("time_limit", time_limit, Int(low=1, none=True))
    if time_limit is not None:  # the inner env's TimeLimit, which the adapter's max_steps reads
        kwargs = {**kwargs, "max_episode_steps": time_limit}
    # The env checker runs once, on the outside (gym.make of the recipe's id).
    maze_env = gym.make(
        env_id, continuing_task=False, reset_target=False, disable_env_checker=True, **kwargs
    )
    if goal_cell is None:
        maze_map: Any = maze_env.unwrapped.maze.maze_map  # type: ignore[attr-defined]
        row, col = np.argwhere(np.array(maze_map, dtype=object) != 1)[-1]
        goal_cell = (int(row), int(col))
    return MazeTask(maze_env, goal_cell)


def point_maze(
    env_id: str,
    *,
    goal_cell: tuple[int, int] | None = None,
    continuing_task: bool = False,
    reset_target: bool = False,
    time_limit: int | None = None,
    **kwargs: Any,
) -> SensorimotorAdapter:
    """Make a gymnasium-robotics PointMaze with the sensorimotor protocol (the ``maze`` extra).

    The ball is pushed by a 2-D force through the maze to one goal. What the recipe sets, and
    why:

    - **pose**: ``achieved_goal``, the ball's ``(x, y)``; the env's ``observation`` (position and
      velocity, as navigation researchers train on it) holds it too.
    - **goal**: the centre of ``goal_cell`` for every reset (:class:`MazeTask`), training and
      measuring alike, so every start of a measurement rolls out to the same goal.
    - **episodes**: ``continuing_task=False``, so an episode *terminates* at the goal (the
      protocol's success; gymnasium-robotics' default continues to the time limit), and
      ``reset_target=False`` (its default: the goal never moves). Either set otherwise is an
      error. The step limit is the env's (UMaze 300, Medium 600), or ``time_limit``.
    - **motor vectors**: the force applied, the action clipped to the actuator's range [-1, 1]
      as the env clips it (the force in newtons is 100 times it, the actuator's gear).
    - **success**: the env's own ``info["success"]`` (within 0.45 of the goal).
    - **starts**: ``evaluation_starts(n)`` draws ``n`` positions (default
      :data:`MAZE_STARTS_PER_CELL` per free cell) uniformly over the free area, the ball clear
      of the walls and off the goal, velocity zero; training resets draw from the same
      distribution with the env's generator.
    - **observation**: the env's goal-conditioned ``Dict`` (``observation``, ``achieved_goal``,
      ``desired_goal``) as it is, for SB3's ``MultiInputPolicy`` (and ``HerReplayBuffer``);
      ``desired_goal`` is constant here.
    - **reward**: the env's (sparse by default: 1 on the goal, which ends the episode); the
      shipped SAC and TD3 entries train on -1/0 (:class:`smembed.envs.StepCost`, a zoo
      ``env_wrapper``). The measurement never reads rewards.

    Parameters
    ----------
    env_id : str
        A gymnasium-robotics PointMaze id (``"PointMaze_UMaze-v3"``, ``"PointMaze_Medium-v3"``).
    goal_cell : tuple of int, optional
        ``(row, col)`` of the goal; default :data:`POINT_MAZES`' for the id, else the free cell
        last in row order.
    continuing_task, reset_target : bool, default=False
        Must stay False (above).
    time_limit : int, optional
        Steps per episode instead of the id's (a larger ``maze_map`` needs more): the wrapped
        env's limit, where rollouts cap (``max_episode_steps=`` would cap only the outside).
    **kwargs
        Passed to ``gym.make(env_id, ...)`` (``reward_type``, ``maze_map``, ``render_mode``).

    Returns
    -------
    SensorimotorAdapter

    Raises
    ------
    ImportError
        Without gymnasium-robotics and mujoco: naming the ``maze`` extra.
    """
    task = _maze_task(env_id, goal_cell, continuing_task, reset_target, kwargs, time_limit)
    per_cell = MAZE_STARTS_PER_CELL * len(task.free)

    def starts(n: int | None, rng: np.random.Generator) -> npt.NDArray[np.float64]:
        n = check("n", n, Int(low=1, none=True))
        return task.sample_positions(per_cell if n is None else n, rng)

    def is_success(e: Any, obs: Any, reward: Any, terminated: bool, info: Any) -> bool:
        return bool(info["success"]) if "success" in info else bool(e.success(obs))

    return SensorimotorAdapter(
        task,
        pose=lambda e: e.achieved_goal.copy(),
        start_in_reset=True,  # MazeTask.reset places the ball at options["start"]
        motor_vectors=lambda a: np.clip(np.asarray(a, dtype=np.float64), -1.0, 1.0),
        evaluation_starts=starts,
        is_success=is_success,
    )
