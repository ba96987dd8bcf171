"""The PointMaze recipes (gymnasium-robotics on MuJoCo; the ``maze`` extra, which CI installs).

Both env checkers run over every recipe id in ``test_recipes.py``; here: the starts, the fixed
goal, the success flag, poses and motor vectors, exact copies, a tiny training through the
callback, and the one-line error without the extra.
"""

import copy
import sys

import gymnasium as gym
import numpy as np
import pytest
import scipy.stats

from smembed.embedding import RandomPolicy
from smembed.embedding.callback import SensorimotorEmbeddingCallback
from smembed.embedding.recipes import MAZE_GOAL_RADIUS, POINT_MAZES
from smembed.embedding.rollouts import rollout

UMAZE = "SensorimotorPointMaze-UMaze-v3"


@pytest.fixture(scope="module")
def umaze():
    return gym.make(UMAZE)


def _maze(env):
    return env.unwrapped.env.env.unwrapped  # adapter -> MazeTask -> gymnasium-robotics env


def _cells(env, xy):
    maze = _maze(env).maze
    return np.array([maze.cell_xy_to_rowcol(p) for p in np.atleast_2d(xy)])


def test_the_ids_name_the_mazes_and_keep_their_step_limits():
    assert {gym.make(i).unwrapped.max_steps for i in POINT_MAZES} == {300, 600}
    medium = gym.make("SensorimotorPointMaze-Medium-v3")
    assert _maze(medium).maze.maze_map[6][6] == 0 and medium.unwrapped.env.goal_cell == (6, 6)


def test_every_reset_has_the_one_goal_at_its_cell_centre(umaze):
    task = umaze.unwrapped.env
    centre = _maze(umaze).maze.cell_rowcol_to_xy(np.array(task.goal_cell))
    for seed in range(5):
        obs, _ = umaze.reset(seed=seed)
        np.testing.assert_array_equal(obs["desired_goal"], centre)
        np.testing.assert_array_equal(_maze(umaze).goal, centre)


def _admissible_area(env, cells, step=0.01):
    """Share of each free cell where a start may lie, on a fine grid (clear of walls, off goal)."""
    task = env.unwrapped.env
    maze = _maze(env).maze
    walls = np.argwhere(np.asarray(maze.maze_map, dtype=object) == 1)
    wall_xy = np.array([maze.cell_rowcol_to_xy(rc) for rc in walls])
    u = np.arange(-0.5 + step / 2, 0.5, step)
    offsets = np.stack(np.meshgrid(u, u), -1).reshape(-1, 2)
    areas = []
    for rc in cells:
        p = maze.cell_rowcol_to_xy(rc) + offsets
        gap = np.maximum(np.abs(p[:, None] - wall_xy[None]) - 0.5, 0)
        clear = np.hypot(gap[..., 0], gap[..., 1]).min(axis=1) >= 0.1  # the ball's radius
        off_goal = np.hypot(*(p - task.goal).T) > MAZE_GOAL_RADIUS
        areas.append(np.mean(clear & off_goal))
    return np.array(areas)


def _uniform_over_free_cells(env, xy):
    free = np.argwhere(np.asarray(_maze(env).maze.maze_map, dtype=object) != 1)
    rc = _cells(env, xy)
    counts = np.array([np.sum(np.all(rc == c, axis=1)) for c in free])
    assert counts.sum() == len(xy)  # all in free cells
    area = _admissible_area(env, free)
    return scipy.stats.chisquare(counts, area / area.sum() * len(xy)).pvalue


def test_evaluation_starts_are_uniform_over_the_free_cells_and_seeded(umaze):
    base = umaze.unwrapped
    default = base.evaluation_starts(rng=np.random.default_rng(0))
    assert default.shape == (70, 2)  # 10 per free cell
    starts = base.evaluation_starts(7000, rng=np.random.default_rng(1))
    assert _uniform_over_free_cells(umaze, starts) > 1e-3
    assert np.all(np.hypot(*(starts - base.env.goal).T) > MAZE_GOAL_RADIUS)
    # Within a cell: uniform in x and in y over its admissible part (the U's far end, cell
    # [-1.5, -0.5]^2, walled left, above and below: x in [-1.4, -0.5], y in [-1.4, -0.6]).
    end = starts[np.all(_cells(umaze, starts) == (3, 1), axis=1)]
    assert scipy.stats.kstest(end[:, 0], scipy.stats.uniform(-1.4, 0.9).cdf).pvalue > 1e-3
    assert scipy.stats.kstest(end[:, 1], scipy.stats.uniform(-1.4, 0.8).cdf).pvalue > 1e-3
    np.testing.assert_array_equal(default, base.evaluation_starts(rng=np.random.default_rng(0)))
    assert not np.array_equal(default, base.evaluation_starts(rng=np.random.default_rng(2)))


def test_training_resets_draw_the_same_distribution_with_zero_velocity(umaze):
    obs = [umaze.reset(seed=s)[0]["observation"] for s in range(600)]
    state = np.array(obs)
    np.testing.assert_array_equal(state[:, 2:], 0.0)
    assert _uniform_over_free_cells(umaze, state[:, :2]) > 1e-3
    again = umaze.reset(seed=3)[0]["observation"]
    np.testing.assert_array_equal(again, state[3])


def test_a_start_is_where_the_ball_is_at_rest_and_the_pose_is_achieved_goal(umaze):
    start = np.array([0.8, -0.9])
    obs, info = umaze.reset(seed=0, options={"start": start})
    np.testing.assert_array_equal(info["pose"], start)
    np.testing.assert_array_equal(obs["observation"], [*start, 0.0, 0.0])
    for _ in range(20):
        obs, _, _, _, info = umaze.step(np.array([1.0, 0.3], dtype=np.float32))
        np.testing.assert_array_equal(info["pose"], obs["achieved_goal"])
    assert info["pose"][0] > start[0]  # pushed to +x, it moved to +x (until the wall)
    assert info["pose"] is not obs["achieved_goal"]


def test_success_is_the_envs_own_flag_and_ends_the_episode(umaze):
    goal = umaze.unwrapped.env.goal
    for offset, expected in ((0.0, True), (MAZE_GOAL_RADIUS - 0.01, True), (0.5, False)):
        _, info = umaze.reset(seed=0, options={"start": goal + np.array([offset, 0.0])})
        assert info["is_success"] is expected
        _, _, terminated, _, info = umaze.step(np.zeros(2, dtype=np.float32))
        assert info["is_success"] is info["success"] is expected is terminated
    walk = rollout(RandomPolicy(umaze.action_space, seed=0), umaze, seed=0, max_steps=300)
    ended = walk.terminated[:, 0]
    assert 0 < ended.sum() < len(ended)
    np.testing.assert_array_equal(walk.reached[:, 0], ended)
    final = np.array([p[0][-1] for p in walk.poses])
    np.testing.assert_array_equal(np.hypot(*(final - goal).T) <= MAZE_GOAL_RADIUS, ended)


def test_motor_vectors_are_the_applied_forces(umaze):
    base = umaze.unwrapped
    got = base.motor_vectors(np.array([[2.0, -3.0], [0.5, 0.1]], dtype=np.float32))
    np.testing.assert_allclose(got, [[1.0, -1.0], [0.5, 0.1]], rtol=1e-6)
    walk = rollout(RandomPolicy(umaze.action_space, seed=1), umaze, seed=1, max_steps=5)
    for a, m in zip(walk.actions, walk.motor, strict=True):
        np.testing.assert_array_equal(m[0], np.asarray(a[0], dtype=np.float64))


def test_copies_step_exactly_as_the_original_and_alone(umaze):
    umaze.reset(seed=0, options={"start": [1.0, 1.0]})
    umaze.step(np.array([-0.5, 0.2], dtype=np.float32))
    twin = copy.deepcopy(umaze)
    actions = np.random.default_rng(0).uniform(-1, 1, (30, 2)).astype(np.float32)
    for a in actions:
        mine, theirs = umaze.step(a)[0], twin.step(a)[0]
        for k in mine:
            np.testing.assert_array_equal(mine[k], theirs[k])
    before = _maze(umaze).point_env.data.qpos.copy()
    twin.step(np.ones(2, dtype=np.float32))
    np.testing.assert_array_equal(_maze(umaze).point_env.data.qpos, before)
    # A closed copy hands its simulation data on; the next copy starts from the original's state.
    twin.close()
    with pytest.raises(AttributeError):
        twin.step(np.zeros(2, dtype=np.float32))
    third = copy.deepcopy(umaze)
    for a in actions[:5]:
        mine, theirs = umaze.step(a)[0], third.step(a)[0]
        np.testing.assert_array_equal(mine["observation"], theirs["observation"])


def test_bad_settings_are_one_line_errors(umaze):
    with pytest.raises(ValueError, match="continuing_task must be False"):
        gym.make(UMAZE, continuing_task=True)
    with pytest.raises(ValueError, match="reset_target must be False"):
        gym.make(UMAZE, reset_target=True)
    with pytest.raises(ValueError, match=r"goal_cell must be a free cell .*got \(0, 0\)"):
        gym.make(UMAZE, goal_cell=(0, 0))
    with pytest.raises(ValueError, match=r"start must be a position .* free cell"):
        umaze.reset(options={"start": [0.0, 0.0]})  # the U's inner wall
    with pytest.raises(ValueError, match="n must be an int >= 1"):
        umaze.unwrapped.evaluation_starts(0)
    with pytest.raises(ValueError, match="options may only hold 'start'"):
        umaze.reset(options={"goal_cell": (3, 1)})


def test_without_the_extra_asking_for_the_env_names_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium_robotics", None)  # import fails
    with pytest.raises(ImportError, match=r"maze extra .*pip install -e '\.\[maze\]'") as info:
        gym.make(UMAZE)
    assert "\n" not in str(info.value)


def test_sac_trains_and_is_measured_through_the_callback(tmp_path):
    from stable_baselines3 import SAC

    env = gym.make(UMAZE)
    model = SAC(
        "MultiInputPolicy",
        env,
        learning_starts=50,
        batch_size=32,
        seed=0,
        policy_kwargs={"net_arch": [16]},
    )
    cb = SensorimotorEmbeddingCallback(
        gym.make(UMAZE),
        eval_freq=100,
        n_eval_starts=6,
        max_steps=40,
        seed=0,
        log_path=tmp_path,
        log_figures=False,
    )
    model.learn(200, callback=cb)
    steps = [row["timesteps"] for row in cb.history]
    assert steps[:3] == [0, 100, 200] and steps[-1] == 200  # (the last update is re-measured)
    assert all(
        0 <= row["procrustes_error"] <= 1 and 0 <= row["success_rate"] <= 1 for row in cb.history
    )
    assert len((tmp_path / "embedding.csv").read_text().splitlines()) == len(steps) + 1


def test_cells_follow_gymnasium_robotics_rule(umaze):
    task, maze = umaze.unwrapped.env, _maze(umaze).maze
    xy = np.random.default_rng(0).uniform(-2.5, 2.5, (200, 2))
    np.testing.assert_array_equal(task.cell_of(xy), [maze.cell_xy_to_rowcol(p) for p in xy])


def test_a_start_is_one_reset_of_the_maze(umaze, monkeypatch):
    """The adapter hands options["start"] to MazeTask.reset (start_in_reset): one reset, no more."""
    task = umaze.unwrapped.env
    calls = []
    real = type(task).reset
    monkeypatch.setattr(
        type(task), "reset", lambda self, **kw: calls.append(kw) or real(self, **kw)
    )
    _, info = umaze.reset(seed=3, options={"start": [0.9, 0.9]})
    assert [c["options"] for c in calls] == [{"start": [0.9, 0.9]}]
    np.testing.assert_array_equal(info["pose"], [0.9, 0.9])
    with pytest.raises(TypeError, match="set_start"):
        type(umaze.unwrapped)(task, pose=lambda e: 0, evaluation_starts=lambda n, r: 0,
                              motor_vectors=lambda a: a)  # fmt: skip
