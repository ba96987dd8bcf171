"""The MiniGrid recipes: a MiniGrid navigation env on one fixed layout, made measurable.

:mod:`embedding.recipes` registers ``SensorimotorMiniGrid-Empty-8x8-v0`` and
``SensorimotorMiniGrid-FourRooms-v0`` from :func:`minigrid` and says what it sets; MiniGrid is
the ``minigrid`` extra, imported when a recipe is made.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from smembed.embedding.adapter import SensorimotorAdapter, pose_change

__all__ = ["MIN_EVALUATION_STARTS", "FixedLayout", "minigrid"]

#: Fewest evaluation starts a MiniGrid recipe accepts. Below it the Procrustes error cannot tell
#: a policy from chance: a random 2-D embedding of n random poses scores 0.55 on average at
#: n = 4 (5th percentile 0.15), 0.80 at n = 8 and 0.84 at n = 10 (2,000 draws of standard
#: normal poses and points; ``tests/embedding/test_recipes.py`` recomputes these).
MIN_EVALUATION_STARTS = 10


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
    """Make a MiniGrid navigation env with the sensorimotor protocol (see :mod:`embedding.recipes`).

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
    fixed, inner = _minigrid_env(env_id, layout_seed, fully_observed, random_start, kwargs)
    goals = _goal_squares(fixed)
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


def _minigrid_env(
    env_id: str,
    layout_seed: int,
    fully_observed: bool,
    random_start: bool,
    kwargs: dict[str, Any],
) -> tuple[FixedLayout, gym.Env[Any, Any]]:
    """Make :func:`minigrid`'s fixed layout and the image-observation env around it."""
    try:
        from minigrid.wrappers import FullyObsWrapper, ImgObsWrapper
    except ImportError as e:  # the optional extra
        raise ImportError(
            f"{env_id} needs minigrid: pip install 'sensorimotor-embedding[minigrid]'"
        ) from e
    fixed = FixedLayout(gym.make(env_id, **kwargs), layout_seed, random_start)
    inner: gym.Env[Any, Any] = ImgObsWrapper(FullyObsWrapper(fixed) if fully_observed else fixed)
    return fixed, inner


def _goal_squares(fixed: Any) -> list[tuple[int, int]]:
    """Reset the (fixed) MiniGrid layout and return the ``(x, y)`` of its goal squares."""
    fixed.reset()
    grid = fixed.unwrapped.grid
    return [
        (x, y)
        for y in range(grid.height)
        for x in range(grid.width)
        if getattr(grid.get(x, y), "type", None) == "goal"
    ]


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
