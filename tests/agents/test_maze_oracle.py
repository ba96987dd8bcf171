"""The PointMaze waypoint oracle (the ``maze`` extra, which CI installs)."""

import gymnasium as gym
import numpy as np
import pytest

from smembed.agents.scripted import WaypointOraclePolicy
from smembed.embedding import RandomPolicy, evaluate, recipes  # noqa: F401  (registers the ids)
from smembed.embedding.rollouts import rollout

UMAZE = "SensorimotorPointMaze-UMaze-v3"


@pytest.fixture(scope="module")
def umaze():
    return gym.make(UMAZE)


def _cells(env, xy):
    maze = env.unwrapped.env.env.unwrapped.maze
    return [tuple(maze.cell_xy_to_rowcol(p)) for p in xy]


def test_it_reaches_the_goal_from_every_start_of_the_umaze(umaze):
    task = umaze.unwrapped.env
    u = np.arange(-2.0, 2.0, 0.2) + 0.1
    grid = np.stack(np.meshgrid(u, u), -1).reshape(-1, 2)
    starts = np.vstack(
        [
            umaze.unwrapped.evaluation_starts(rng=np.random.default_rng(0)),
            grid[task.admissible(grid)],
        ]
    )
    assert len(starts) > 150
    walk = rollout(WaypointOraclePolicy(umaze), umaze, starts)
    assert walk.reached.all()
    assert walk.lengths.max() < 300  # within the env's step limit, with room to spare


def test_it_goes_around_the_wall_along_the_shortest_cell_path(umaze):
    walk = rollout(WaypointOraclePolicy(umaze), umaze, [[-1.0, -1.0]])  # the U's far end
    cells = _cells(umaze, walk.poses[0][0])
    visited = [c for i, c in enumerate(cells) if i == 0 or c != cells[i - 1]]
    assert visited == [(3, 1), (3, 2), (3, 3), (2, 3), (1, 3), (1, 2), (1, 1)]


def test_it_follows_a_moving_goal_of_the_plain_env():
    import gymnasium_robotics  # noqa: F401  (registers PointMaze_UMaze-v3)

    env = gym.make("PointMaze_UMaze-v3", continuing_task=False)  # the env's own random goals
    oracle = WaypointOraclePolicy(env)
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        for _ in range(300):
            obs, _, terminated, truncated, info = env.step(oracle.predict(obs)[0])
            if terminated or truncated:
                break
        assert info["success"], seed


def test_its_embedding_beats_the_random_walk_on_the_same_starts(umaze):
    starts = umaze.unwrapped.evaluation_starts(30, rng=np.random.default_rng(0))
    oracle = evaluate(WaypointOraclePolicy(umaze), umaze, starts, seed=0)
    walk = evaluate(RandomPolicy(umaze.action_space, seed=0), umaze, starts, seed=0)
    assert oracle.success_rate == 1.0
    assert oracle.procrustes_error < walk.procrustes_error


def test_bad_envs_and_observations_are_errors(umaze):
    with pytest.raises(TypeError, match="WaypointOraclePolicy needs a gymnasium-robotics maze"):
        WaypointOraclePolicy(gym.make("FrozenLake-v1"))
    with pytest.raises(ValueError, match="kp must be"):
        WaypointOraclePolicy(umaze, kp=0)
    with pytest.raises(ValueError, match="dict observation"):
        WaypointOraclePolicy(umaze).predict(np.zeros((3, 4)))
