"""Recipes: foreign environments made measurable, registered under their own gymnasium ids.

Importing this module registers

- ``SensorimotorFrozenLake-v1``: gymnasium's ``FrozenLake-v1``, not slippery (``map_name`` /
  ``desc`` as FrozenLake's); pose ``(row, col)``, the four moves as motor vectors, starts on
  every frozen cell but the goal, shortest paths around the holes for optimality. Its
  observation is the state index (``Discrete``), so LSPI's tabular features fit.
- ``SensorimotorMiniGrid-Empty-8x8-v0`` and ``SensorimotorMiniGrid-FourRooms-v0``: MiniGrid's
  (the ``minigrid`` extra: ``pip install "sensorimotor-embedding[minigrid]"``), on one fixed
  layout (``layout_seed``; the same walls, doors and goal for every reset, so all copies of a
  measurement see one world); pose ``(x, y, direction)``, motor vectors from the pose change
  (the actions are egocentric: turn left, turn right, forward), starts on every free cell
  facing right (on a layout with fewer than :data:`MIN_EVALUATION_STARTS` free cells, every
  free cell in all four headings; fewer starts than that is an error), episodes as long as
  MiniGrid's own ``max_steps``. The observation is the
  whole grid as an image (``fully_observed=True``, MiniGrid's ``FullyObsWrapper`` and
  ``ImgObsWrapper``) or the agent's 7x7 view.

``gym.make("smembed.embedding.recipes:SensorimotorFrozenLake-v1")`` imports this module first;
``smembed train`` and rl-baselines3-zoo's ``--gym-packages smembed.embedding.recipes`` too.

Why the recipes live here, beside the adapter, and not in ``envs/``: they are made of
:class:`~smembed.embedding.adapter.SensorimotorAdapter`, and ``envs`` may not import
``embedding``. They import no ``envs`` or ``agents`` either, so the dependency rule holds.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
import scipy.sparse
import scipy.sparse.csgraph

from smembed.embedding.adapter import SensorimotorAdapter, pose_change

__all__ = ["MIN_EVALUATION_STARTS", "RECIPE_IDS", "FixedLayout", "frozen_lake", "minigrid"]

#: Fewest evaluation starts a MiniGrid recipe accepts. Below it the Procrustes error cannot tell
#: a policy from chance: a random 2-D embedding of n random poses scores 0.55 on average at
#: n = 4 (5th percentile 0.15), 0.80 at n = 8 and 0.84 at n = 10 (2,000 draws of standard
#: normal poses and points; ``tests/embedding/test_recipes.py`` recomputes these).
MIN_EVALUATION_STARTS = 10

#: FrozenLake's actions: left, down, right, up, as (d_row, d_col).
LAKE_MOVES = np.array([(0, -1), (1, 0), (0, 1), (-1, 0)], dtype=np.float64)

#: Ids this module registers.
RECIPE_IDS: tuple[str, ...] = (
    "SensorimotorFrozenLake-v1",
    "SensorimotorMiniGrid-Empty-8x8-v0",
    "SensorimotorMiniGrid-FourRooms-v0",
)


# -- FrozenLake ----------------------------------------------------------------------------------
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


# -- MiniGrid ------------------------------------------------------------------------------------
class FixedLayout(gym.Wrapper[Any, Any, Any, Any]):
    """Keep a MiniGrid env on one layout, and start where asked (or at a random free pose).

    Every ``reset`` regenerates the grid with ``layout_seed`` (MiniGrid draws walls, doors and
    the goal from the reset seed), then puts the agent at ``options["start"] = (x, y,
    direction)``, or, without it, at a free cell and heading drawn from the wrapper's own
    generator, which the reset ``seed`` seeds (exploring starts for training).

    Parameters
    ----------
    env : gymnasium.Env
        A MiniGrid env.
    layout_seed : int, default=0
    random_start : bool, default=True
        False keeps MiniGrid's own start for the layout.
    """

    def __init__(self, env: gym.Env[Any, Any], layout_seed: int = 0, random_start: bool = True):
        super().__init__(env)
        if isinstance(layout_seed, bool) or not isinstance(layout_seed, (int, np.integer)):
            raise ValueError(f"layout_seed must be an int; got {layout_seed!r}.")
        self.layout_seed = int(layout_seed)
        self.random_start = bool(random_start)
        self._rng = np.random.default_rng(self.layout_seed)

    def free_cells(self) -> npt.NDArray[np.int64]:
        """Cells ``(x, y)`` the agent can stand on, the goal excluded (for the current layout)."""
        grid = self.env.unwrapped.grid  # type: ignore[attr-defined]
        return np.array(
            [
                (x, y)
                for y in range(grid.height)
                for x in range(grid.width)
                if grid.get(x, y) is None
            ],
            dtype=np.int64,
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Regenerate the fixed layout and place the agent (see the class docstring)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = dict(options or {})
        start = options.pop("start", None)
        obs, info = self.env.reset(seed=self.layout_seed, options=options or None)
        base = self.env.unwrapped
        # The layout is drawn; what happens next follows the caller's seed (gymnasium's seeding).
        base.np_random = self._rng
        if start is None and self.random_start:
            cells = self.free_cells()
            x, y = cells[self._rng.integers(len(cells))]
            start = (x, y, self._rng.integers(4))
        if start is not None:
            x, y, d = (int(v) for v in np.asarray(start).reshape(-1)[:3])
            cell = base.grid.get(x, y)  # type: ignore[attr-defined]
            if not (0 <= x < base.width and 0 <= y < base.height) or (  # type: ignore[attr-defined]
                cell is not None and not cell.can_overlap()
            ):
                raise ValueError(f"start must be a free cell (x, y, direction); got {start}.")
            base.agent_pos = (x, y)  # type: ignore[attr-defined]
            base.agent_dir = d % 4  # type: ignore[attr-defined]
            obs = base.gen_obs()  # type: ignore[attr-defined]
        return obs, info


def minigrid(
    env_id: str,
    *,
    layout_seed: int = 0,
    fully_observed: bool = True,
    random_start: bool = True,
    headings: tuple[int, ...] | None = None,
    **kwargs: Any,
) -> SensorimotorAdapter:
    """Make a MiniGrid navigation env with the sensorimotor protocol (see the module docstring).

    Parameters
    ----------
    env_id : str
        A MiniGrid id (``"MiniGrid-Empty-8x8-v0"``, ``"MiniGrid-FourRooms-v0"``, ...) whose task
        is to walk to a goal square.
    layout_seed : int, default=0
        The one layout of every reset.
    fully_observed : bool, default=True
        Observe the whole grid as an image (else the agent's 7x7 view).
    random_start : bool, default=True
        Training episodes start at a random free pose (else MiniGrid's start).
    headings : tuple of int, optional
        Headings of the evaluation starts (0 right, 1 down, 2 left, 3 up), on every free cell.
        None: facing right, or all four when the layout has fewer than
        :data:`MIN_EVALUATION_STARTS` free cells (DoorKey-5x5 has 4).
    **kwargs
        Passed to ``gym.make(env_id, ...)``.

    Returns
    -------
    SensorimotorAdapter

    Raises
    ------
    ValueError
        Fewer than :data:`MIN_EVALUATION_STARTS` evaluation starts (cells x headings), or no
        goal square.
    """
    try:
        from minigrid.wrappers import FullyObsWrapper, ImgObsWrapper
    except ImportError as e:  # the optional extra
        raise ImportError(
            f"{env_id} needs minigrid: pip install 'sensorimotor-embedding[minigrid]'"
        ) from e
    fixed = FixedLayout(gym.make(env_id, **kwargs), layout_seed, random_start)
    inner: gym.Env[Any, Any] = ImgObsWrapper(FullyObsWrapper(fixed) if fully_observed else fixed)
    base = fixed.unwrapped
    fixed.reset()
    goals = [
        (x, y)
        for y in range(base.grid.height)  # type: ignore[attr-defined]
        for x in range(base.grid.width)  # type: ignore[attr-defined]
        if getattr(base.grid.get(x, y), "type", None) == "goal"  # type: ignore[attr-defined]
    ]
    if not goals:
        raise ValueError(f"env_id must be a MiniGrid env with a goal square; {env_id} has none.")
    starts = _minigrid_starts(env_id, fixed.free_cells(), headings)

    def on_goal(e: Any, obs: Any, reward: Any, terminated: bool, info: Any) -> bool:
        return bool(terminated) and tuple(int(v) for v in e.unwrapped.agent_pos) in goals

    def set_start(e: Any, pose: npt.NDArray[np.float64]) -> Any:
        return e.reset(options={"start": pose})[0]

    return SensorimotorAdapter(
        inner,
        pose=lambda e: (*e.unwrapped.agent_pos, e.unwrapped.agent_dir),
        set_start=set_start,
        pose_motor=pose_change({2: 4}),
        evaluation_starts=lambda n, rng: starts,
        is_success=on_goal,
    )


def _minigrid_starts(
    env_id: str, cells: npt.NDArray[np.int64], headings: tuple[int, ...] | None
) -> npt.NDArray[np.float64]:
    """Return the starts ``(x, y, heading)``: every free cell in each heading (see minigrid)."""
    if headings is None:
        headings = (0,) if len(cells) >= MIN_EVALUATION_STARTS else (0, 1, 2, 3)
    if not headings or any(h not in (0, 1, 2, 3) for h in headings):
        raise ValueError(f"headings must be a tuple of 0, 1, 2, 3; got {headings!r}.")
    starts = np.array(
        [(x, y, h) for h in headings for x, y in cells.tolist()], dtype=np.float64
    ).reshape(-1, 3)
    if len(starts) < MIN_EVALUATION_STARTS:
        raise ValueError(
            f"env_id {env_id} must offer at least {MIN_EVALUATION_STARTS} evaluation starts "
            f"(free cells x headings; below that a random embedding scores well); got "
            f"{len(cells)} free cells x {len(headings)} headings = {len(starts)} (give more "
            "headings, up to (0, 1, 2, 3), or a larger layout)."
        )
    return starts


def _register() -> None:
    if "SensorimotorFrozenLake-v1" not in gym.registry:
        gym.register("SensorimotorFrozenLake-v1", entry_point=f"{__name__}:frozen_lake")
    for name in ("Empty-8x8", "FourRooms"):
        if f"SensorimotorMiniGrid-{name}-v0" not in gym.registry:
            gym.register(
                f"SensorimotorMiniGrid-{name}-v0",
                entry_point=f"{__name__}:minigrid",
                kwargs={"env_id": f"MiniGrid-{name}-v0"},
            )


_register()
