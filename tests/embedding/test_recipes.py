import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from scipy.spatial import procrustes as scipy_procrustes
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from smembed.embedding import RandomPolicy, evaluate
from smembed.embedding.recipes import RECIPE_IDS
from smembed.embedding.rollouts import resolve_max_steps

DOCS = Path(__file__).resolve().parents[2] / "docs" / "adapting.md"


@pytest.mark.parametrize("env_id", RECIPE_IDS, ids=RECIPE_IDS)
def test_every_recipe_is_an_ordinary_gymnasium_env(env_id):
    env = gym.make(env_id)
    assert env.spec.id == env_id
    gymnasium_check_env(env, skip_render_check=True)
    sb3_check_env(gym.make(env_id))


def test_minigrid_keeps_its_own_step_limit_and_one_layout():
    env = gym.make("SensorimotorMiniGrid-Empty-8x8-v0")
    assert resolve_max_steps(env, None) == 256  # MiniGrid's 4 * 8 * 8, not a silent 100
    rooms = gym.make("SensorimotorMiniGrid-FourRooms-v0")
    grids = []
    for seed in (1, 2):
        rooms.reset(seed=seed)
        grids.append(rooms.unwrapped.env.unwrapped.grid.encode()[..., 0])
    np.testing.assert_array_equal(grids[0], grids[1])  # same walls, doors and goal
    other = gym.make("SensorimotorMiniGrid-FourRooms-v0", layout_seed=5)
    other.reset(seed=1)
    assert not np.array_equal(other.unwrapped.env.unwrapped.grid.encode()[..., 0], grids[0])


class _GridReader:
    """Reads the agent and the goal off MiniGrid's full-grid image; walks right, then down."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        out = []
        for image in np.asarray(observation):
            x, y = np.argwhere(image[..., 0] == 10)[0]  # OBJECT_TO_IDX["agent"]
            gx, gy = np.argwhere(image[..., 0] == 8)[0]  # OBJECT_TO_IDX["goal"]
            heading = image[x, y, 2]
            want = 0 if x < gx else 1 if y < gy else 2 if x > gx else 3
            if heading == want:
                out.append(2)  # forward
            else:
                out.append(1 if (want - heading) % 4 == 1 else 0)
        return np.array(out), None


def test_a_minigrid_recipe_is_made_by_id_and_measured_end_to_end():
    env = gym.make("SensorimotorMiniGrid-Empty-8x8-v0")
    r = evaluate(_GridReader(), env, seed=0)
    starts = r.trajectories.starts
    assert r.n_points == 35 and np.all(starts[:, 2] == 0)  # every free cell, facing right
    assert r.success_rate == 1.0
    gx, gy = 6, 6
    expected = (gx - starts[:, 0]) + (gy - starts[:, 1]) + (starts[:, 1] < gy)
    np.testing.assert_array_equal(r.trajectories.lengths[:, 0], expected)
    # Motor vectors are pose changes: a forward step to the right, a right turn.
    first = [m[0][0] for m in r.trajectories.motor if len(m[0])]
    assert {tuple(v) for v in first} <= {(1.0, 0.0, 0.0), (0.0, 0.0, 1.0)}
    walk = evaluate(RandomPolicy(env.action_space, seed=0), env, seed=0, max_steps=64)
    assert r.procrustes_error < walk.procrustes_error


def _python_blocks(text):
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_dozen_line_how_to_runs_as_written():
    blocks = _python_blocks(DOCS.read_text())
    recipe = next(b for b in blocks if "gym.register" in b)
    assert len([ln for ln in recipe.splitlines() if ln.strip()]) <= 20
    namespace: dict = {}
    try:
        exec(recipe, namespace)
        exec(next(b for b in blocks if "evaluate(" in b), namespace)
        report = namespace["report"]
        starts = [(r, c) for r in range(3) for c in range(12)]  # the adapter's evaluation_starts
        np.testing.assert_array_equal(report.poses, starts)
        disparity = scipy_procrustes(report.poses, report.points)[2]
        assert report.procrustes_error == pytest.approx(disparity)
        env = gym.make("MyCliffWalking-v0")
        sb3_check_env(env)
        assert not env.unwrapped.guesses_success
    finally:
        gym.registry.pop("MyCliffWalking-v0", None)
