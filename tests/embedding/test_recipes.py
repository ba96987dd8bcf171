import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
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
        assert report.n_points == 36 and 0.0 <= report.procrustes_error <= 1.0
        env = gym.make("MyCliffWalking-v0")
        sb3_check_env(env)
        assert not env.unwrapped.guesses_success
    finally:
        gym.registry.pop("MyCliffWalking-v0", None)


@pytest.mark.parametrize(
    ("env_id", "kwargs", "n_starts", "headings"),
    [
        ("MiniGrid-DoorKey-5x5-v0", {}, 16, {0, 1, 2, 3}),  # 4 free cells: all four headings
        ("MiniGrid-Empty-5x5-v0", {}, 32, {0, 1, 2, 3}),
        ("MiniGrid-Empty-8x8-v0", {}, 35, {0}),  # enough cells: facing right, as before
        ("MiniGrid-Empty-8x8-v0", {"headings": (0, 2)}, 70, {0, 2}),
    ],
    ids=["doorkey-5x5", "empty-5x5", "empty-8x8", "empty-8x8-two-headings"],
)
def test_minigrid_starts_are_cells_times_headings(env_id, kwargs, n_starts, headings):
    from smembed.embedding.recipes import minigrid

    starts = minigrid(env_id, **kwargs).unwrapped.evaluation_starts(None, None)
    assert len(starts) == n_starts == len({tuple(s) for s in starts})
    assert set(starts[:, 2].astype(int)) == headings


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"headings": (0,)}, r"at least 10 evaluation starts .* got 4 free cells x 1 headings"),
        ({"headings": (5,)}, r"headings must be a tuple of 0, 1, 2, 3; got \(5,\)"),
    ],
)
def test_minigrid_refuses_fewer_starts_than_the_embedding_needs(kwargs, match):
    from smembed.embedding.recipes import minigrid

    with pytest.raises(ValueError, match=match):
        minigrid("MiniGrid-DoorKey-5x5-v0", **kwargs)


def test_the_minimum_of_starts_is_where_a_random_embedding_stops_scoring_well():
    """Recompute the numbers MIN_EVALUATION_STARTS's comment gives."""
    from scipy.spatial import procrustes

    from smembed.embedding.recipes import MIN_EVALUATION_STARTS

    rng = np.random.default_rng(0)
    mean = {}
    for n in (3, 4, 5, 6, 8, 10):
        draws = [procrustes(rng.standard_normal((n, 2)), rng.standard_normal((n, 2)))[2]]
        draws += [
            procrustes(rng.standard_normal((n, 2)), rng.standard_normal((n, 2)))[2]
            for _ in range(1999)
        ]
        mean[n] = np.mean(draws)
    assert (round(mean[4], 2), round(mean[8], 2), round(mean[10], 2)) == (0.55, 0.8, 0.84)
    assert mean[MIN_EVALUATION_STARTS] > 0.8 > mean[MIN_EVALUATION_STARTS - 4]


def test_doorkey_through_the_callback_warns_on_the_console_when_meaningless(tmp_path):
    from stable_baselines3.common.logger import configure

    from smembed.embedding.callback import SensorimotorEmbeddingCallback
    from smembed.embedding.recipes import minigrid
    from smembed.embedding.writers import MeaninglessMeasurementWarning

    class Turning:  # turns left forever: every trajectory the same
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.zeros(len(obs), dtype=np.int64), None

    class Model:
        num_timesteps = 0
        policy = None

        def __init__(self):
            self.logger = configure(str(tmp_path), ["csv"])

        def predict(self, *a, **k):
            return Turning().predict(*a, **k)

        def get_env(self):
            return None

    env = minigrid("MiniGrid-DoorKey-5x5-v0")
    cb = SensorimotorEmbeddingCallback(env, log_path=tmp_path, log_figures=False, max_steps=8)
    cb.init_callback(Model())
    with pytest.warns(MeaninglessMeasurementWarning, match="all trajectories identical"):
        cb.checkpoint()
    assert cb.history[-1]["n_points"] == 16
