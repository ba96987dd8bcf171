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

- ``SensorimotorPointMaze-UMaze-v3`` and ``SensorimotorPointMaze-Medium-v3``: gymnasium-robotics'
  PointMaze on MuJoCo (the ``maze`` extra: ``pip install "sensorimotor-embedding[maze]"``), a
  ball pushed by 2-D forces to one fixed goal (:func:`point_maze` says what is set and why):
  pose ``achieved_goal``, the applied forces as motor vectors, the env's own ``success``, starts
  uniform over the free cells at rest, episodes that end at the goal
  (``continuing_task=False``), the goal-conditioned ``Dict`` observation for
  ``MultiInputPolicy``.

``gym.make("smembed.embedding.recipes:SensorimotorFrozenLake-v1")`` imports this module first;
``smembed train`` and rl-baselines3-zoo's ``--gym-packages smembed.embedding.recipes`` too.

Why the recipes live here, beside the adapter, and not in ``envs/``: they are made of
:class:`~smembed.embedding.adapter.SensorimotorAdapter`, and ``envs`` may not import
``embedding``. They import no ``envs`` or ``agents`` either, so the dependency rule holds.

Each family is a module of its own (:mod:`embedding.recipe_frozen_lake`,
:mod:`embedding.recipe_minigrid`, :mod:`embedding.recipe_point_maze`); this one registers their
ids and re-exports their names, so ``smembed.embedding.recipes:<function>`` stays each id's
entry point. A new recipe is a ``recipe_<name>.py`` beside them, its id in :data:`RECIPE_IDS`
and its ``gym.register`` in :func:`_register`.
"""

from __future__ import annotations

import gymnasium as gym

from smembed.embedding.recipe_frozen_lake import LAKE_MOVES as LAKE_MOVES
from smembed.embedding.recipe_frozen_lake import frozen_lake
from smembed.embedding.recipe_minigrid import MIN_EVALUATION_STARTS, FixedLayout, minigrid
from smembed.embedding.recipe_point_maze import MAZE_EXTRA as MAZE_EXTRA
from smembed.embedding.recipe_point_maze import MAZE_GOAL_RADIUS as MAZE_GOAL_RADIUS
from smembed.embedding.recipe_point_maze import MAZE_STARTS_PER_CELL as MAZE_STARTS_PER_CELL
from smembed.embedding.recipe_point_maze import POINT_MAZES, MazeTask, point_maze
from smembed.embedding.recipe_point_maze import _import_point_maze as _import_point_maze

__all__ = [
    "MIN_EVALUATION_STARTS",
    "POINT_MAZES",
    "RECIPE_IDS",
    "FixedLayout",
    "MazeTask",
    "frozen_lake",
    "minigrid",
    "point_maze",
]

#: Ids this module registers.
RECIPE_IDS: tuple[str, ...] = (
    "SensorimotorFrozenLake-v1",
    "SensorimotorMiniGrid-Empty-8x8-v0",
    "SensorimotorMiniGrid-FourRooms-v0",
    "SensorimotorPointMaze-UMaze-v3",
    "SensorimotorPointMaze-Medium-v3",
)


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
    for recipe_id, (maze_id, _) in POINT_MAZES.items():
        if recipe_id not in gym.registry:
            gym.register(
                recipe_id, entry_point=f"{__name__}:point_maze", kwargs={"env_id": maze_id}
            )


_register()
