"""The pose echo null model (:class:`embedding.nulls.PoseEchoPolicy`)."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from smembed import envs  # noqa: F401  (registers GridWorld-v0, RovingEye-v0)
from smembed.embedding import PoseEchoPolicy, evaluate
from smembed.embedding.rollouts import rollout

BOX_OBS = spaces.Box(-5.0, 5.0, (4,), dtype=np.float64)
BOX_ACT = spaces.Box(np.float32([-1.0, 0.0]), np.float32([1.0, 5.0]), dtype=np.float32)
MAZE_LIKE = spaces.Dict(
    {
        "observation": spaces.Box(-np.inf, np.inf, (4,)),
        "achieved_goal": spaces.Box(-np.inf, np.inf, (2,)),
        "desired_goal": spaces.Box(-np.inf, np.inf, (2,)),
    }
)


def _batch(space, n, seed=0):
    space.seed(seed)
    samples = [space.sample() for _ in range(n)]
    if isinstance(space, spaces.Dict):
        return samples, {k: np.stack([s[k] for s in samples]) for k in space.spaces}
    return samples, np.stack(samples)


def test_the_same_seed_draws_the_same_map_and_another_seed_another():
    _, obs = _batch(BOX_OBS, 20)
    a, _ = PoseEchoPolicy(BOX_OBS, BOX_ACT, seed=3).predict(obs)
    b, _ = PoseEchoPolicy(BOX_OBS, BOX_ACT, seed=3).predict(obs)
    c, _ = PoseEchoPolicy(BOX_OBS, BOX_ACT, seed=4).predict(obs)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.05


def test_the_weights_are_glorot_uniform_and_the_biases_zero():
    echo = PoseEchoPolicy(BOX_OBS, BOX_ACT, seed=0, hidden=32)
    assert echo.w1.shape == (32, 4) and echo.w2.shape == (2, 32)
    assert np.abs(echo.w1).max() <= np.sqrt(6 / 36) and np.abs(echo.w2).max() <= np.sqrt(6 / 34)
    assert np.abs(echo.w1).max() > 0.5 * np.sqrt(6 / 36)
    assert not echo.b1.any() and not echo.b2.any()


def test_box_actions_stay_in_bounds_even_for_huge_observations():
    echo = PoseEchoPolicy(spaces.Box(-np.inf, np.inf, (4,)), BOX_ACT, seed=0)
    obs = np.random.default_rng(0).normal(scale=1e4, size=(500, 4))
    actions, state = echo.predict(obs)
    assert state is None and actions.shape == (500, 2) and actions.dtype == np.float32
    assert np.all(actions >= BOX_ACT.low) and np.all(actions <= BOX_ACT.high)
    assert all(BOX_ACT.contains(a) for a in actions)


def test_nearby_observations_give_nearby_actions_and_far_ones_differ():
    echo = PoseEchoPolicy(BOX_OBS, BOX_ACT, seed=1)
    rng = np.random.default_rng(1)
    x = rng.uniform(-2, 2, size=(200, 4))
    step = rng.normal(size=(200, 4))
    step *= 1e-4 / np.linalg.norm(step, axis=1, keepdims=True)
    near = np.abs(echo.predict(x + step)[0] - echo.predict(x)[0]).max()
    assert near < 1e-3  # Lipschitz: a 1e-4 move of the observation moves the action by < 1e-3
    actions = echo.predict(x)[0]
    assert actions.std(axis=0).min() > 0.05  # not a constant map


def test_a_single_observation_gets_a_single_action():
    echo = PoseEchoPolicy(BOX_OBS, BOX_ACT, seed=0)
    _, obs = _batch(BOX_OBS, 5)
    single, _ = echo.predict(obs[2])
    assert single.shape == (2,)
    np.testing.assert_array_equal(single, echo.predict(obs)[0][2])


def test_dict_observations_are_flattened_as_gymnasium_flattens_them():
    echo = PoseEchoPolicy(MAZE_LIKE, BOX_ACT, seed=0)
    samples, batch = _batch(MAZE_LIKE, 7)
    expected = np.stack([spaces.flatten(MAZE_LIKE, s) for s in samples])
    np.testing.assert_allclose(echo.flatten(batch), expected)
    assert echo.n_inputs == spaces.flatdim(MAZE_LIKE) == 8
    # A batch and its observations one at a time give the same actions.
    actions, _ = echo.predict(batch)
    for s, a in zip(samples, actions, strict=True):
        np.testing.assert_allclose(echo.predict(s)[0], a, rtol=1e-6)


@pytest.mark.parametrize(
    "space",
    [
        spaces.Discrete(6, start=2),
        spaces.MultiDiscrete([3, 4]),
        spaces.MultiBinary(5),
        spaces.Tuple((spaces.Discrete(3), spaces.Box(-1, 1, (2,)))),
        spaces.Dict({"cell": spaces.Discrete(4), "pos": spaces.Box(-1, 1, (2,))}),
    ],
    ids=["discrete", "multidiscrete", "multibinary", "tuple", "dict-mixed"],
)
def test_other_observation_spaces_flatten_as_gymnasium_does(space):
    echo = PoseEchoPolicy(space, BOX_ACT, seed=0)
    space.seed(0)
    samples = [space.sample() for _ in range(6)]
    for s in samples:
        np.testing.assert_allclose(echo.flatten(s)[0], spaces.flatten(space, s))


def test_uint8_images_are_scaled_as_sb3_scales_them():
    image = spaces.Box(0, 255, (6, 6, 1), dtype=np.uint8)
    echo = PoseEchoPolicy(image, BOX_ACT, seed=0)
    obs = np.full((2, 6, 6, 1), 255, dtype=np.uint8)
    np.testing.assert_allclose(echo.flatten(obs), np.ones((2, 36)))


def test_a_discrete_action_space_gets_the_argmax_in_its_range():
    act = spaces.Discrete(5, start=-2)
    echo = PoseEchoPolicy(BOX_OBS, act, seed=0)
    _, obs = _batch(BOX_OBS, 300)
    actions, _ = echo.predict(obs)
    assert actions.dtype == np.int64 and actions.shape == (300,)
    assert np.all((actions >= -2) & (actions <= 2))
    assert len(np.unique(actions)) > 1
    z = np.tanh(obs @ echo.w1.T) @ echo.w2.T
    np.testing.assert_array_equal(actions, -2 + z.argmax(axis=1))
    assert np.ndim(echo.predict(obs[0])[0]) == 0


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"action_space": spaces.MultiDiscrete([3, 3])}, TypeError, r"action_space .*MultiDisc"),
        (
            {"action_space": spaces.Box(-np.inf, np.inf, (2,))},
            ValueError,
            r"action_space must be a bounded Box; got Box\(-inf",
        ),
        ({"observation_space": spaces.Text(5)}, TypeError, r"observation_space must be .*Text"),
        (
            {"observation_space": spaces.Dict({"a": BOX_OBS, "words": spaces.Text(4)})},
            TypeError,
            r"observation_space\['words'\] must be one of .*Text",
        ),
        ({"hidden": 0}, ValueError, "hidden must be an int >= 1; got 0"),
    ],
    ids=["multidiscrete-action", "unbounded-action", "text-obs", "text-in-dict", "hidden"],
)
def test_unsupported_spaces_and_bad_settings_are_named(kwargs, error, match):
    args = {"observation_space": BOX_OBS, "action_space": BOX_ACT, "seed": 0, **kwargs}
    with pytest.raises(error, match=match):
        PoseEchoPolicy(**args)


def test_it_rolls_out_in_gridworld_one_predict_per_step():
    env = gym.make("GridWorld-v0", layout="open")
    echo = PoseEchoPolicy(env.observation_space, env.action_space, seed=0)
    a = rollout(echo, env, max_steps=20, seed=0)
    b = rollout(echo, env, max_steps=20, seed=0)
    assert a.n_starts == 99
    for ma, mb in zip(a.motor, b.motor, strict=True):
        np.testing.assert_array_equal(ma[0], mb[0])


@pytest.mark.slow
def test_it_is_measured_on_the_eye_as_any_policy():
    env = gym.make("RovingEye-v0", action_type="continuous")
    echo = PoseEchoPolicy(env.observation_space, env.action_space, seed=0)
    report = evaluate(echo, env, n_starts=8, seed=0, max_steps=30)
    assert report.n_points == 8 and 0.0 <= report.procrustes_error <= 1.0
