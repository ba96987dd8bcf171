"""The batch protocol (reset_batch, step_batch) gives exactly the trajectories of per-copy steps."""

import gymnasium as gym
import numpy as np
import pytest

from smembed import envs  # noqa: F401  (registers the ids)
from smembed.agents.scripted import GradientPolicy
from smembed.embedding import RandomPolicy, rollout
from tests.embedding.helpers import GreedyPolicy, ImageObservation


def _blob_image(h=70, w=90):
    yy, xx = np.mgrid[0:h, 0:w]
    img = np.exp(-((xx - 55) ** 2 + (yy - 30) ** 2) / (2 * 14.0**2))
    img += 0.4 * np.exp(-((xx - 20) ** 2 + (yy - 50) ** 2) / (2 * 9.0**2))
    return np.rint(20 + 150 * img).astype(np.uint8)


def assert_same(a, b):
    np.testing.assert_array_equal(a.starts, b.starts)
    for name in ("returns", "scores", "lengths", "reached"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in ("actions", "motor", "poses"):
        for x, y in zip(getattr(a, name), getattr(b, name), strict=True):
            for u, v in zip(x, y, strict=True):
                assert u.dtype == v.dtype, name
                np.testing.assert_array_equal(u, v, err_msg=name)
    assert a.d_motor == b.d_motor and a.score_discount == b.score_discount


def both(policy_fn, env, **kwargs):
    batched = rollout(policy_fn(), env, batch=True, **kwargs)
    copies = rollout(policy_fn(), env, batch=False, **kwargs)
    return batched, copies


GRIDS = [
    {"layout": "four-rooms"},
    {"layout": "barrier", "n_actions": 8},
]


@pytest.mark.parametrize("kwargs", GRIDS, ids=["four-rooms", "barrier-8"])
def test_grid_world_batch_equals_copies(kwargs):
    env = gym.make("GridWorld-v0", max_episode_steps=30, **kwargs)
    greedy = both(lambda: GreedyPolicy(env), env, seed=0)
    assert greedy[0].reached.all()
    assert_same(*greedy)
    # random walks: most are cut by the TimeLimit, some start on or wander onto the goal
    starts = np.vstack([env.unwrapped.evaluation_starts(), [env.unwrapped.goal]])
    walk = both(lambda: RandomPolicy(env.action_space, seed=1), env, starts=starts, n_samples=2)
    assert not walk[0].reached.all() and walk[0].reached.any()
    assert_same(*walk)


def test_grid_world_onehot_batch_equals_copies():
    env = gym.make("GridWorld-v0", layout="u-maze", obs_type="onehot", max_episode_steps=40)
    walk = both(lambda: RandomPolicy(env.action_space, seed=3), env, seed=0, n_samples=3)
    assert walk[0].reached.any()
    assert_same(*walk)


EYES = [
    {"action_type": "discrete16"},
    {"action_type": "continuous"},
    {"action_type": "continuous", "ballistic": True},
]


@pytest.mark.parametrize("kwargs", EYES, ids=["discrete16", "continuous", "ballistic"])
def test_roving_eye_batch_equals_copies(kwargs):
    env = gym.make("RovingEye-v0", image=_blob_image(), eye_size=15, max_steps=25, **kwargs)
    starts = env.unwrapped.evaluation_starts(n=60, rng=np.random.default_rng(0))
    assert_same(*both(lambda: GradientPolicy(env), env, starts=starts))
    walk = both(lambda: RandomPolicy(env.action_space, seed=2), env, starts=starts, n_samples=2)
    assert_same(*walk)


def test_the_batch_path_is_the_default_only_where_it_is_exact(monkeypatch):
    grid = gym.make("GridWorld-v0")
    calls = []
    original = type(grid.unwrapped).step_batch

    def spy(self, *args):
        calls.append(len(args[0]))
        return original(self, *args)

    monkeypatch.setattr(type(grid.unwrapped), "step_batch", spy)
    rollout(GreedyPolicy(grid), grid)
    assert calls, "a plain gym.make env takes the batch path"
    calls.clear()
    wrapped = ImageObservation(gym.make("GridWorld-v0"))  # changes observations: copies
    rollout(RandomPolicy(wrapped.action_space, seed=0), wrapped)
    assert not calls
    with pytest.raises(ValueError, match="batch=True needs an env whose unwrapped env has"):
        rollout(RandomPolicy(wrapped.action_space, seed=0), wrapped, batch=True)


def test_step_batch_rejects_bad_actions():
    grid = gym.make("GridWorld-v0").unwrapped
    with pytest.raises(ValueError, match=r"actions must be in 0..3"):
        grid.step_batch([[1.0, 1.0]], [4], [0])
    eye = gym.make("RovingEye-v0", image=_blob_image(), eye_size=15).unwrapped
    with pytest.raises(ValueError, match=r"actions must be ints in 0..15"):
        eye.step_batch([[30.0, 30.0]], [16], [0])
