"""Actions outside the action space and malformed layouts are clear errors, never a silent move."""

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smembed.envs.grid_world import MOVES
from smembed.envs.layouts import FREE, GOAL, WALL, parse_layout


@pytest.fixture
def grid():
    env = gym.make("GridWorld-v0").unwrapped
    env.reset(seed=0)
    return env


@pytest.mark.parametrize("action", [-1, 4, 1.0, "1", None, np.array([1]), True + 4])
def test_gridworld_rejects_actions_outside_its_space(grid, action):
    before = grid.state
    with pytest.raises(ValueError, match=r"action must be an int in \[0, 3\]; got"):
        grid.step(action)
    assert grid.state == before  # -1 used to move West (the last action)


@pytest.mark.parametrize("action", [np.int64(2), np.array(2), 2])
def test_gridworld_takes_integer_actions_of_every_kind(grid, action):
    ref = gym.make("GridWorld-v0").unwrapped
    ref.reset(seed=0)
    assert grid.step(action)[0] == ref.step(2)[0]


@pytest.mark.parametrize(
    ("kwargs", "action"),
    [
        ({"action_type": "continuous"}, np.zeros(3)),
        ({"action_type": "continuous"}, [np.nan, 0.0]),
        ({"action_type": "continuous"}, "up"),
        ({}, -1),
        ({}, 16),
        ({}, 2.0),
    ],
)
def test_roving_eye_rejects_actions_outside_its_space(kwargs, action):
    env = gym.make("RovingEye-v0", **kwargs).unwrapped
    env.reset(seed=0)
    pose = env.pose
    with pytest.raises(ValueError, match="action must be"):
        env.step(action)
    assert env.pose == pose


@pytest.mark.parametrize(
    ("layout", "match"),
    [
        (["G"], "a free cell besides the goal"),
        (42, r"layout must be one of \[.*\] or a non-empty list of strings; got 42"),
        ("open ", "layout must be one of"),
    ],
)
def test_degenerate_layouts_are_errors(layout, match):
    with pytest.raises(ValueError, match=match):
        gym.make("GridWorld-v0", layout=layout)


@settings(max_examples=150, deadline=None)
@given(
    st.lists(
        st.text(alphabet=[WALL, FREE, GOAL, "x"], min_size=0, max_size=5), min_size=0, max_size=5
    )
)
def test_parse_layout_returns_a_consistent_grid_or_raises_value_error(rows):
    try:
        free, goal = parse_layout(rows, MOVES[:4])
    except ValueError:
        return  # every malformed layout is a ValueError, never IndexError or TypeError
    grid = np.array([list(r) for r in rows])
    np.testing.assert_array_equal(free, grid != WALL)
    assert grid[goal] == GOAL and (grid == GOAL).sum() == 1 and free.sum() >= 2
    env = gym.make("GridWorld-v0", layout=rows).unwrapped
    starts = env.evaluation_starts()
    assert len(starts) == free.sum() - 1 and not (starts == goal).all(axis=1).any()
