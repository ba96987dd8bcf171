"""StepCost: the -1/0 reward a zoo hyperparameter file can name."""

import gymnasium as gym
import numpy as np
import pytest

import smembed.envs  # noqa: F401  (registers the envs)
from smembed._checks import ParameterError
from smembed.envs import StepCost


def test_step_cost_subtracts_the_cost_and_changes_nothing_else():
    """On a made-up corridor: the same transitions, every reward lower by exactly the cost."""
    layout = ["G....", "#.##.", "....."]
    plain = gym.make("GridWorld-v0", layout=layout)
    costly = StepCost(gym.make("GridWorld-v0", layout=layout), cost=0.25)
    rng = np.random.default_rng(3)
    actions = rng.integers(0, plain.action_space.n, size=60)
    for e in (plain, costly):
        e.reset(seed=0)
    a, b = [], []
    for act in actions:
        ra = plain.step(int(act))
        rb = costly.step(int(act))
        np.testing.assert_array_equal(ra[0], rb[0])
        assert ra[2:4] == rb[2:4]
        a.append(float(ra[1]))
        b.append(float(rb[1]))
        if ra[2] or ra[3]:
            break
    np.testing.assert_allclose(np.array(b), np.array(a) - 0.25)
    assert costly.cost == 0.25


@pytest.mark.parametrize("cost", [float("nan"), float("inf"), "1", True])
def test_step_cost_rejects_a_cost_that_is_no_finite_number(cost):
    with pytest.raises(ParameterError, match=r"^cost must be a finite number; got "):
        StepCost(gym.make("GridWorld-v0"), cost=cost)
