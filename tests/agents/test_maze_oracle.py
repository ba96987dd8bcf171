"""The PointMaze waypoint oracle (the ``maze`` extra, which CI installs)."""

import gymnasium as gym
import numpy as np
import pytest

from smembed.agents.scripted import WaypointOraclePolicy
from smembed.embedding import RandomPolicy, evaluate, recipes  # noqa: F401  (registers the ids)
from smembed.embedding.rollouts import rollout

UMAZE = "SensorimotorPointMaze-UMaze-v3"
MEDIUM = "SensorimotorPointMaze-Medium-v3"
#: A made-up open room (4 x 5 free cells), goal in a corner: ties everywhere off its row and
#: column, and shortest cell paths as long as the Manhattan distance.
ROOM = [[1] * 7] + [[1, 0, 0, 0, 0, 0, 1] for _ in range(4)] + [[1] * 7]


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


def _at_rest(env, starts):
    """The goal-conditioned observations at ``starts`` with zero velocity."""
    goal = env.unwrapped.env.goal
    return {
        "observation": np.column_stack([starts, np.zeros_like(starts)]),
        "desired_goal": np.tile(goal, (len(starts), 1)),
    }


@pytest.mark.slow
@pytest.mark.parametrize(
    ("env_id", "n_starts"), [(UMAZE, 70), (MEDIUM, 200)], ids=["umaze", "medium"]
)
def test_every_draw_reaches_the_goal_from_every_start(env_id, n_starts):
    env = gym.make(env_id)
    starts = env.unwrapped.evaluation_starts(n_starts, rng=np.random.default_rng(1))
    for k in range(
        3
    ):  # at the largest jitter allowed: aim points up to the ball's radius off a wall
        oracle = WaypointOraclePolicy(env, jitter=1.0, seed=np.random.default_rng([1, k]))
        walk = rollout(oracle, env, starts)
        assert walk.reached.all(), (k, starts[~walk.reached])
        assert walk.lengths.max() < env.unwrapped.max_steps


def test_draws_act_differently_and_a_seed_repeats_its_draw(umaze):
    starts = umaze.unwrapped.evaluation_starts(70, rng=np.random.default_rng(0))
    obs = _at_rest(umaze, starts)
    act = {s: WaypointOraclePolicy(umaze, jitter=0.5, seed=s).predict(obs)[0] for s in (0, 1)}
    assert np.abs(act[0] - act[1]).max() > 0.1
    again = WaypointOraclePolicy(umaze, jitter=0.5, seed=np.random.default_rng(0))
    np.testing.assert_array_equal(again.predict(obs)[0], act[0])
    # the aim points are off the centres by up to half the most that keeps the ball off the walls
    task = umaze.unwrapped.env
    bound = 0.5 * (task.scaling / 2 - task.clearance)
    offset = np.abs(again.aims - WaypointOraclePolicy(umaze).aims)[~task.walls.ravel()]
    assert bound / 2 < offset.max() <= bound
    # the UMaze has no ties between cells: tie-breaks alone leave the reference's path
    tied = WaypointOraclePolicy(umaze, seed=3)
    np.testing.assert_array_equal(tied.next_cell, WaypointOraclePolicy(umaze).next_cell)
    np.testing.assert_array_equal(tied.predict(obs)[0], WaypointOraclePolicy(umaze).predict(obs)[0])


def test_tie_breaks_pick_only_next_cells_on_a_shortest_path_and_each_of_them():
    env = gym.make(UMAZE, maze_map=ROOM, goal_cell=(4, 5))
    rows, cols = np.shape(ROOM)
    goal = 4 * cols + 5
    cells = [r * cols + c for r in range(1, 5) for c in range(1, 6) if r * cols + c != goal]
    manhattan = {i: abs(i // cols - 4) + abs(i % cols - 5) for i in range(rows * cols)}
    chosen = {i: set() for i in cells}
    for seed in range(8):
        step = WaypointOraclePolicy(env, seed=seed).next_cell[goal]
        for i in cells:
            assert abs(step[i] // cols - i // cols) + abs(step[i] % cols - i % cols) == 1
            assert manhattan[step[i]] == manhattan[i] - 1, (seed, i, step[i])
            chosen[i].add(int(step[i]))
    # off the goal's row and column both ways towards it are shortest: the draws take both
    ties = [i for i in cells if i // cols != 4 and i % cols != 5]
    assert len(ties) == 12 and all(len(chosen[i]) == 2 for i in ties)
    # and the ball gets there on this made-up map too
    starts = env.unwrapped.evaluation_starts(40, rng=np.random.default_rng(0))
    walk = rollout(WaypointOraclePolicy(env, jitter=1.0, seed=0), env, starts)
    assert walk.reached.all()


@pytest.mark.parametrize("jitter", [-0.1, 1.5, float("nan"), "0.5"])
def test_a_bad_jitter_is_a_one_line_error(umaze, jitter):
    with pytest.raises(ValueError, match=r"^jitter must be a number in \[0, 1\]; got .*\.$") as e:
        WaypointOraclePolicy(umaze, jitter=jitter, seed=0)
    assert "\n" not in str(e.value)


def test_bad_envs_and_observations_are_errors(umaze):
    with pytest.raises(TypeError, match="WaypointOraclePolicy needs a gymnasium-robotics maze"):
        WaypointOraclePolicy(gym.make("FrozenLake-v1"))
    with pytest.raises(ValueError, match="kp must be"):
        WaypointOraclePolicy(umaze, kp=0)
    with pytest.raises(ValueError, match="dict observation"):
        WaypointOraclePolicy(umaze).predict(np.zeros((3, 4)))
