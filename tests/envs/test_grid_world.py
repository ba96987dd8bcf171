import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from smembed import envs
from smembed.envs import LAYOUTS, Action, GridWorldEnv

VARIANTS = [
    {},
    {"obs_type": "onehot"},
    {"n_actions": 8},
    {"layout": "barrier", "n_actions": 8, "obs_type": "onehot"},
    *({"layout": name} for name in sorted(LAYOUTS)),
]


def _id(kw):
    return ",".join(f"{k}={v}" for k, v in kw.items()) or "default"


@pytest.mark.parametrize("kwargs", VARIANTS, ids=_id)
def test_check_env(kwargs):
    gym_check_env(gym.make("GridWorld-v0", **kwargs).unwrapped)
    sb3_check_env(gym.make("GridWorld-v0", **kwargs))


def test_make_without_prior_import():
    code = (
        "import gymnasium as gym; e = gym.make('smembed.envs:GridWorld-v0'); "
        "print(e.spec.max_episode_steps)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "100"


def test_registered_ids_listed():
    assert all(i in gym.registry for i in envs.ENV_IDS)


def _rollout(seed, n=300):
    env = gym.make("GridWorld-v0", layout="four-rooms", n_actions=8)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out += [obs, r, term, tuple(info["pose"])]
        if term or trunc:
            out.append(env.reset()[0])
    return out


def test_same_seed_same_rollout():
    assert _rollout(3) == _rollout(3)
    assert _rollout(3) != _rollout(4)


def test_moves_walls_and_edges():
    env = GridWorldEnv(layout="barrier")
    env.reset(options={"start": (5, 0)})
    _, r, term, _, info = env.step(Action.NORTH)  # (4, 0) is a wall
    assert tuple(info["pose"]) == (5.0, 0.0) and r == 0.0 and not term
    _, _, _, _, info = env.step(Action.WEST)  # off the grid
    assert tuple(info["pose"]) == (5.0, 0.0)
    _, _, _, _, info = env.step(Action.SOUTH)
    assert tuple(info["pose"]) == (6.0, 0.0)
    env.reset(options={"start": (0, 3)})
    _, _, _, _, info = env.step(Action.NORTH)  # off the top edge
    assert tuple(info["pose"]) == (0.0, 3.0)


def test_reaching_goal_terminates_with_success():
    env = GridWorldEnv(layout="open")
    _, info = env.reset(options={"start": (0, 1)})
    assert info["is_success"] is False
    _, r, term, trunc, info = env.step(Action.WEST)
    assert (r, term, trunc, info["is_success"]) == (1.0, True, False, True)
    assert info["pose"].dtype == np.float64 and tuple(info["pose"]) == (0.0, 0.0)


def test_diagonal_moves_and_motor_vectors():
    env = GridWorldEnv(layout="open", n_actions=8)
    env.reset(options={"start": (5, 5)})
    _, _, _, _, info = env.step(Action.NORTH_EAST)
    assert tuple(info["pose"]) == (4.0, 6.0)
    mv = env.motor_vectors(np.arange(8))
    assert mv.shape == (8, 2)
    np.testing.assert_allclose(np.linalg.norm(mv, axis=1), [1, 1, 1, 1, *[np.sqrt(2)] * 4])
    # the motor vector is the commanded displacement, also when the move is blocked
    np.testing.assert_array_equal(env.motor_vectors([Action.NORTH]), [[-1.0, 0.0]])
    with pytest.raises(ValueError, match=r"actions must be in 0\.\.7"):
        env.motor_vectors([8])
    assert GridWorldEnv().motor_vectors([0, 1, 2, 3]).tolist() == [[-1, 0], [0, 1], [1, 0], [0, -1]]


def test_infos_are_fresh_objects():
    env = GridWorldEnv(obs_type="onehot")
    o1, i1 = env.reset(seed=0)
    o2, _, _, _, i2 = env.step(0)
    assert i1["pose"] is not i2["pose"] and o1 is not o2
    assert o2.dtype == np.float32 and o2.sum() == 1.0


def test_bfs_lengths_hand_checked():
    layout = [
        "G.#",
        ".##",
        "...",
    ]
    env = GridWorldEnv(layout=layout)
    starts = env.evaluation_starts()
    # free cells row-major without the goal: (0,1), (1,0), (2,0), (2,1), (2,2)
    assert starts.tolist() == [[0, 1], [1, 0], [2, 0], [2, 1], [2, 2]]
    assert env.shortest_path_lengths(starts).tolist() == [1, 1, 2, 3, 4]
    env8 = GridWorldEnv(layout=layout, n_actions=8)
    assert env8.shortest_path_lengths(starts).tolist() == [1, 1, 2, 2, 3]


def test_bfs_on_barrier_goes_around():
    env = GridWorldEnv(layout="barrier")
    # (5, 0) is two rows below (3, 0) but must walk around the wall's end at column 8
    assert env.shortest_path_lengths([(3, 0), (5, 0)]).tolist() == [3, 2 * 8 + 5 + 0]


def test_reset_with_start_and_errors():
    env = GridWorldEnv(layout="barrier")
    obs, info = env.reset(options={"start": (6, 3)})
    assert tuple(info["pose"]) == (6.0, 3.0) and obs == env.state_of((6, 3))
    with pytest.raises(ValueError, match=r"\(row 4, column 2\) is a wall"):
        env.reset(options={"start": (4, 2)})
    with pytest.raises(ValueError, match="must lie on the grid"):
        env.reset(options={"start": (10, 0)})
    with pytest.raises(ValueError, match="integer"):
        env.reset(options={"start": (1.5, 0)})


def test_evaluation_starts():
    env = GridWorldEnv(layout="open")
    starts = env.evaluation_starts()
    assert starts.shape == (99, 2) and [0, 0] not in starts.tolist()
    sub = env.evaluation_starts(10, rng=np.random.default_rng(0))
    assert sub.shape == (10, 2) and len({tuple(p) for p in sub}) == 10
    np.testing.assert_array_equal(sub, env.evaluation_starts(10, rng=np.random.default_rng(0)))
    with pytest.raises(ValueError, match=r"n must be an int in \[1, 99\]"):
        env.evaluation_starts(100)


@pytest.mark.parametrize(
    ("layout", "match"),
    [
        ("nope", r"layout must be one of \['barrier', 'corridors', 'four-rooms'"),
        (["G..", ".."], "row 1 has 2 characters, row 0 has 3"),
        (["...", "..."], "exactly one goal 'G'; found 0"),
        (["G..", "..G"], r"found 2 at \(row 0, column 0\), \(row 1, column 2\)"),
        (["G.x"], "unknown character 'x' at row 0, column 2"),
        (["G#.", "##."], r"2 cannot: \(row 0, column 2\), \(row 1, column 2\)"),
        ([], "non-empty list of strings"),
        ([""], "row 0 is empty"),
    ],
)
def test_malformed_layouts(layout, match):
    with pytest.raises(ValueError, match=match):
        GridWorldEnv(layout=layout)


def test_diagonals_make_cells_reachable():
    layout = ["G#", "#."]
    with pytest.raises(ValueError, match="cannot"):
        GridWorldEnv(layout=layout)
    assert GridWorldEnv(layout=layout, n_actions=8).shortest_path_lengths([(1, 1)]).tolist() == [1]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_actions": 6}, "n_actions must be 4 or 8; got 6"),
        ({"obs_type": "pixels"}, "obs_type must be 'index' or 'onehot'"),
        ({"render_mode": "human"}, "render_mode must be one of"),
        ({"cell_size": 2}, "cell_size must be an int >= 4"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GridWorldEnv(**kwargs)


def test_render_modes():
    env = GridWorldEnv(layout="barrier", render_mode="ansi", cell_size=10)
    env.reset(options={"start": (9, 9)})
    text = env.render()
    rows = text.splitlines()
    assert rows[0][0] == "G" and rows[4] == "########.." and rows[9][9] == "A"
    rgb = GridWorldEnv(layout="barrier", render_mode="rgb_array", cell_size=10)
    rgb.reset(options={"start": (9, 9)})
    img = rgb.render()
    assert img.shape == (100, 100, 3) and img.dtype == np.uint8
    assert tuple(img[45, 5]) == (60, 60, 60)  # wall cell
    assert tuple(img[5, 5]) == (60, 180, 75)  # goal cell
    assert tuple(img[95, 95]) == (220, 40, 40)  # agent


def test_deepcopy_shares_tables_not_state():
    import copy

    env = GridWorldEnv(layout="four-rooms")
    env.reset(seed=5, options={"start": (0, 0)})
    twin = copy.deepcopy(env)
    assert twin.next_state is env.next_state and twin._next is env._next
    assert twin.np_random is not env.np_random
    assert twin.np_random.integers(1 << 30) == env.np_random.integers(1 << 30)
    twin.step(Action.SOUTH)
    assert env.state == env.state_of((0, 0)) and twin.state == env.state_of((1, 0))
    with pytest.raises(ValueError, match="read-only"):
        env.next_state[0, 0] = 1
