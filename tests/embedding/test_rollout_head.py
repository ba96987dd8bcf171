"""The head that evaluate and evaluate_ballistic share: a timed rollout and the starts' count."""

import gymnasium as gym
import pytest

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.embedding import RandomPolicy
from smembed.embedding.pipeline import _rollout_head


def test_rollout_head_times_the_rollout_and_checks_the_starts():
    env = gym.make("GridWorld-v0", layout="open")
    policy = RandomPolicy(env.action_space, seed=0)
    timings: dict[str, float] = {}
    trajs = _rollout_head(policy, env, [(9, 0), (0, 9), (5, 5)], timings, 2, max_steps=5, seed=0)
    assert trajs.n_starts == 3 and trajs.lengths.max() <= 5 and timings["rollout"] > 0
    with pytest.raises(ValueError, match=r"n_components must be an int in \[1, n - 1\] = \[1, 2\]"):
        _rollout_head(policy, env, [(9, 0), (0, 9), (5, 5)], {}, 3, seed=0)
    with pytest.raises(ValueError, match="one trajectory only"):
        _rollout_head(policy, env, [(9, 0)], {}, 1, seed=0)
