import copy
import math

import cv2
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from smembed import envs
from smembed.envs import EyeAction, PoseObservation, RovingEyeEnv, default_image
from smembed.envs.saliency import DIRECTIONS


def _blob_image(h=60, w=80, centre=(50, 28), width=10.0):
    yy, xx = np.mgrid[0:h, 0:w]
    img = np.exp(-((xx - centre[0]) ** 2 + (yy - centre[1]) ** 2) / (2 * width**2))
    return np.rint(30 + 200 * img).astype(np.uint8)


SMALL = {"image": _blob_image(), "eye_size": 9}

VARIANTS = [
    ("RovingEye-v0", {}),
    ("RovingEye-v0", {"action_type": "continuous"}),
    ("RovingEyeBallistic-v0", {}),
    ("RovingEye-v0", {"eye_size": 18, "step_size": 3.0, "render_mode": "rgb_array"}),
    ("RovingEye-v0", {**SMALL, "action_type": "continuous", "render_mode": "rgb_array"}),
]


def _id(case):
    env_id, kw = case
    kw = {k: ("array" if k == "image" else v) for k, v in kw.items()}
    return env_id + "," + ",".join(f"{k}={v}" for k, v in kw.items())


@pytest.fixture(scope="module")
def env():
    return RovingEyeEnv()


@pytest.mark.parametrize("case", VARIANTS, ids=[_id(c) for c in VARIANTS])
def test_check_env(case):
    env_id, kwargs = case
    gym_check_env(gym.make(env_id, **kwargs).unwrapped)
    sb3_check_env(gym.make(env_id, **kwargs))


def test_registered():
    assert {"RovingEye-v0", "RovingEyeBallistic-v0"} <= set(envs.ENV_IDS)
    assert all(i in gym.registry for i in envs.ENV_IDS)
    b = gym.make("RovingEyeBallistic-v0").unwrapped
    assert b.ballistic and b.action_type == "continuous"


def _rollout(seed, kwargs, n=250):
    env = gym.make("RovingEye-v0", **kwargs)
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs.tobytes(), tuple(info["pose"])]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out += [obs.tobytes(), r, term, trunc, tuple(info["pose"])]
        if term or trunc:
            out.append(env.reset()[0].tobytes())
    return out


@pytest.mark.parametrize("kwargs", [{}, {"action_type": "continuous"}], ids=["discrete", "cont"])
def test_same_seed_same_rollout(kwargs):
    assert _rollout(3, kwargs) == _rollout(3, kwargs)
    assert _rollout(3, kwargs) != _rollout(4, kwargs)


@pytest.mark.parametrize("eye_size", [27, 28])
def test_subpixel_sampling_equals_slicing_at_integer_poses(eye_size):
    env = RovingEyeEnv(eye_size=eye_size)
    img, c = env.image, eye_size // 2
    rng = np.random.default_rng(0)
    lo, hi = env.scene.pose_low.astype(int), env.scene.pose_high.astype(int)
    corners = [(lo[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1]), (hi[0], lo[1])]
    for x, y in [
        *corners,
        *zip(rng.integers(lo[0], hi[0] + 1, 30), rng.integers(lo[1], hi[1] + 1, 30), strict=True),
    ]:
        obs, info = env.reset(options={"start": (x, y)})
        assert tuple(info["pose"]) == (x, y)
        np.testing.assert_array_equal(
            obs[..., 0], img[y - c : y - c + eye_size, x - c : x - c + eye_size]
        )
    # half way between two pixels: the mean of both windows (bilinear), up to rounding
    x, y = 100, 80
    obs, _ = env.reset(options={"start": (x + 0.5, y)})
    a = img[y - c : y - c + eye_size, x - c : x - c + eye_size].astype(float)
    b = img[y - c : y - c + eye_size, x - c + 1 : x - c + 1 + eye_size].astype(float)
    assert np.abs(obs[..., 0] - (a + b) / 2).max() <= 1.0


def test_moves_directions_and_motor_vectors(env):
    env.reset(options={"start": (150, 100)})
    _, _, _, _, info = env.step(EyeAction.E)
    assert tuple(info["pose"]) == (155.0, 100.0)
    _, _, _, _, info = env.step(EyeAction.N)
    assert tuple(info["pose"]) == (155.0, 95.0)
    _, _, _, _, info = env.step(EyeAction.SSW)
    np.testing.assert_allclose(
        info["pose"], (155 - 5 * math.sin(math.pi / 8), 95 + 5 * math.cos(math.pi / 8))
    )
    mv = env.motor_vectors(np.arange(16))
    assert mv.shape == (16, 2)
    np.testing.assert_allclose(np.linalg.norm(mv, axis=1), 5.0)
    np.testing.assert_allclose(mv, 5.0 * DIRECTIONS)
    with pytest.raises(ValueError, match=r"actions must be in 0\.\.15"):
        env.motor_vectors([16])
    cont = RovingEyeEnv(action_type="continuous")
    np.testing.assert_allclose(cont.motor_vectors([[0.5, -2.0], [1, 1]]), [[2.5, -5.0], [5, 5]])
    ball = RovingEyeEnv(action_type="continuous", ballistic=True)
    span = ball.scene.pose_high - ball.scene.pose_low
    assert ball.max_displacement == span.max()


def test_pose_is_kept_in_the_pose_domain(env):
    lo, hi = env.scene.pose_low, env.scene.pose_high
    env.reset(options={"start": (lo[0] + 2, lo[1] + 1)})
    _, _, _, _, info = env.step(EyeAction.NW)
    np.testing.assert_array_equal(info["pose"], lo)  # clipped per coordinate
    # starts inside the image but outside the pose domain are clipped in too
    _, info = env.reset(options={"start": (0, env.image.shape[0] - 1)})
    assert tuple(info["pose"]) == (lo[0], hi[1])
    cont = RovingEyeEnv(action_type="continuous", ballistic=True)
    cont.reset(options={"start": (100, 100)})
    _, _, _, _, info = cont.step(np.array([1.0, 1.0], np.float32))
    np.testing.assert_array_equal(info["pose"], hi)


def test_reaching_the_goal_terminates_and_pays_the_distance_reward(env):
    gx, gy = env.goal
    _, info = env.reset(options={"start": (gx - 11, gy)})
    assert info["is_success"] is False and info["distance_to_goal"] == pytest.approx(11.0)
    _, r, term, trunc, info = env.step(EyeAction.E)
    assert (r, term, trunc) == (0.0, False, False)  # zero reward on the way
    _, r, term, trunc, info = env.step(EyeAction.E)
    assert term and not trunc and info["is_success"] is True
    assert info["distance_to_goal"] == pytest.approx(1.0)
    assert r == pytest.approx(1 - 1.0 / env.diagonal)
    # starting on the goal is a success at once
    _, info = env.reset(options={"start": (gx + 3, gy)})
    assert info["is_success"] is True


def test_truncation_pays_the_distance_reward():
    env = RovingEyeEnv(max_steps=3)
    gx, gy = env.goal
    env.reset(options={"start": (gx, gy - 40)})
    rewards = []
    for _ in range(3):
        _, r, term, trunc, info = env.step(EyeAction.N)  # away from the goal
        rewards.append(r)
    assert trunc and not term and info["is_success"] is False
    assert rewards[:2] == [0.0, 0.0]
    assert rewards[2] == pytest.approx(1 - 55.0 / env.diagonal)


def test_ballistic_episode_is_one_jump():
    env = gym.make("RovingEyeBallistic-v0")
    base = env.unwrapped
    start = np.array([200.0, 150.0])
    env.reset(options={"start": start})
    exact = ((base.goal - start) / base.max_displacement).astype(np.float32)
    _, r, term, trunc, info = env.step(exact)
    assert term and not trunc and r == pytest.approx(1.0, abs=1e-4)
    env.reset(options={"start": start})
    _, r, term, trunc, info = env.step(np.zeros(2, np.float32))
    assert term and not trunc and info["is_success"] is False  # no action follows a jump
    assert r == pytest.approx(1 - np.hypot(*(start - base.goal)) / base.diagonal)


def test_infos_and_observations_are_fresh(env):
    o1, i1 = env.reset(seed=0)
    o2, _, _, _, i2 = env.step(0)
    assert i1["pose"] is not i2["pose"] and o1 is not o2
    assert i2["pose"].dtype == np.float64 and o2.dtype == np.uint8 and o2.shape == (28, 28, 1)
    assert set(i2) == {"pose", "distance_to_goal", "is_success"}


def test_random_starts_are_in_the_goal_region(env):
    env.reset(seed=1)
    for _ in range(50):
        _, info = env.reset()
        x, y = info["pose"].astype(int)
        assert env.region_map[y, x] == env.goal_index and not info["is_success"]


def test_evaluation_starts(env):
    starts = env.evaluation_starts(rng=np.random.default_rng(0))
    assert starts.shape == (100, 2) and len(np.unique(starts, axis=0)) == 100
    x, y = starts.astype(int).T
    assert np.all(env.region_map[y, x] == env.goal_index)
    assert np.all(env.distances_to_goal(starts) > env.goal_radius)
    again = env.evaluation_starts(rng=np.random.default_rng(0))
    np.testing.assert_array_equal(starts, again)
    assert env.evaluation_starts(n=7).shape == (7, 2)
    # the same candidates whatever the action type
    cont = RovingEyeEnv(action_type="continuous", ballistic=True)
    np.testing.assert_array_equal(cont.evaluation_starts(rng=np.random.default_rng(0)), starts)
    with pytest.raises(ValueError, match=r"n must be an int >= 1 or None; got 0"):
        env.evaluation_starts(n=0)
    n_all = len(env.start_candidates)
    with pytest.raises(ValueError, match=rf"n must be an int in \[1, {n_all}\]; got 100000"):
        env.evaluation_starts(n=100_000)
    np.testing.assert_array_equal(env.evaluation_starts(n=n_all), env.start_candidates)


def test_region_starts_are_uniform_whatever_the_gradient_policy_does():
    # the default does not look at any policy: the starts the gradient policy cannot finish
    # from are drawn as often as their share of the region
    env = RovingEyeEnv(image="flower.jpg")
    reach = env.reach_steps()
    fails = {tuple(p) for p in env.start_candidates[reach < 0]}
    assert 0.3 < len(fails) / len(reach) < 0.7  # flower.jpg: about half (docs/roving-eye.md)
    starts = env.evaluation_starts(n=400, rng=np.random.default_rng(1))
    share = np.mean([tuple(p) in fails for p in starts])
    assert abs(share - len(fails) / len(reach)) < 0.1
    # the named filter keeps only the starts it finishes from
    picky = RovingEyeEnv(image="flower.jpg", eval_starts="gradient-reachable")
    chosen = picky.evaluation_starts(n=50, rng=np.random.default_rng(1))
    assert not {tuple(p) for p in chosen} & fails
    with pytest.raises(ValueError, match=r"eval_starts must be one of .*'region'.*; got 'best'"):
        RovingEyeEnv(eval_starts="best")


def test_sample_image_names_and_missing_files():
    env = RovingEyeEnv(image="flower.jpg")
    np.testing.assert_array_equal(env.image, default_image("flower.jpg"))
    with pytest.raises(FileNotFoundError, match=r"one of \['china.jpg', 'flower.jpg'\]; no file"):
        RovingEyeEnv(image="no-such-photo.png")


def test_no_evaluation_start_when_the_gradient_policy_never_arrives(monkeypatch):
    env = RovingEyeEnv(eval_starts="gradient-reachable")
    monkeypatch.setattr(env, "reach_steps", lambda index=None: np.full(np.size(index), -1))
    with pytest.raises(ValueError, match="there is no evaluation start"):
        env.evaluation_starts()
    n_ok = int(np.count_nonzero(RovingEyeEnv().reach_steps() > 0))
    picky = RovingEyeEnv(eval_starts="gradient-reachable")
    with pytest.raises(ValueError, match=rf"n must be an int in \[1, {n_ok}\]; got 100000"):
        picky.evaluation_starts(n=100_000)


def test_most_of_the_region_is_reachable_by_the_gradient_policy(env):
    reach = env.reach_steps()
    assert reach.shape == (len(env.start_candidates),) and reach.min() >= -1
    assert np.mean(reach > 0) > 0.9
    # memoised in the shared scene, and the same through any index
    np.testing.assert_array_equal(RovingEyeEnv().reach_steps([5, 3, 5]), reach[[5, 3, 5]])


def test_gradient_rollout_stops_bouncing_eyes_as_failures():
    # a 2-cycle stops early with -1: the same answer as running max_steps moves
    from smembed.envs.roving_eye import gradient_rollout

    env = RovingEyeEnv(image="flower.jpg")
    sc, pick = env.scene, np.arange(0, len(env.start_candidates), 97)
    starts = env.start_candidates[pick]
    fast = gradient_rollout(sc, starts, env.step_size, env.goal, env.goal_radius, 100)
    assert (fast < 0).any() and (fast > 0).any()
    pos = starts.copy()  # the environment itself, 100 steps from each failing start
    for i in np.flatnonzero(fast < 0)[:5]:
        env.reset(options={"start": pos[i]})
        for _ in range(100):
            obs = env._observe()[None]
            _, _, terminated, truncated, info = env.step(int(env.gradient_directions(obs)[0]))
            if terminated or truncated:
                break
        assert truncated and not info["is_success"]


def test_perception_equals_the_filter_field(env):
    rng = np.random.default_rng(2)
    lo, hi = env.scene.pose_low.astype(int), env.scene.pose_high.astype(int)
    xs, ys = rng.integers(lo[0], hi[0] + 1, 200), rng.integers(lo[1], hi[1] + 1, 200)
    eyes = np.stack([env.reset(options={"start": (x, y)})[0] for x, y in zip(xs, ys, strict=True)])
    field = np.stack([env.scene.grad_x[ys, xs], env.scene.grad_y[ys, xs]], axis=1) @ DIRECTIONS.T
    np.testing.assert_allclose(env.scene.responses(eyes), field, atol=2e-3)
    agree = env.gradient_directions(eyes) == field.argmax(axis=1)
    assert agree.mean() > 0.98


def test_deepcopy_and_make_share_the_scene():
    env = gym.make("RovingEye-v0")
    twin = copy.deepcopy(env)
    assert twin.unwrapped.scene is env.unwrapped.scene
    assert twin.unwrapped._candidates is env.unwrapped._candidates  # no per-copy start lists
    big = [k for k, v in vars(twin.unwrapped).items() if getattr(v, "nbytes", 0) > 1000]
    assert big == []
    assert gym.make("RovingEye-v0").unwrapped.scene is env.unwrapped.scene
    twin.reset(options={"start": (100, 100)})
    env.reset(options={"start": (200, 100)})
    assert twin.unwrapped.pose != env.unwrapped.pose


def test_render_draws_regions_goal_and_eye():
    env = RovingEyeEnv(render_mode="rgb_array", render_scale=2)
    env.reset(options={"start": (100, 100)})
    f1 = env.render()
    assert f1.shape == (2 * 214, 2 * 320, 3) and f1.dtype == np.uint8
    env.reset(options={"start": (200, 60)})
    f2 = env.render()
    diff = np.any(f1 != f2, axis=2)
    _, xs = np.nonzero(diff)
    assert 2 * (100 - 14) - 2 <= xs.min() and xs.max() <= 2 * (200 + 14) + 2  # only the eyes moved
    assert RovingEyeEnv().render() is None


def test_image_from_path_and_float_array(tmp_path):
    img = _blob_image()
    path = tmp_path / "blob.png"
    cv2.imwrite(str(path), img)
    a = RovingEyeEnv(image=str(path), eye_size=9)
    b = RovingEyeEnv(image=img.astype(np.float64) / 255.0, eye_size=9)
    rgb = RovingEyeEnv(image=np.repeat(img[..., None], 3, axis=2), eye_size=9)
    for other in (b, rgb):
        np.testing.assert_array_equal(other.image, a.image)
        assert other.scene is a.scene
    np.testing.assert_allclose(a.goal, (50, 28), atol=1)


def test_default_image_is_the_half_size_photograph():
    img = default_image()
    assert img.shape == (214, 320) and img.dtype == np.uint8


def test_pose_observation_wrapper():
    env = PoseObservation(gym.make("RovingEye-v0"))
    obs, info = env.reset(options={"start": (120.5, 90)})
    assert obs.tolist() == [120.5, 90.0] and obs is not info["pose"]
    obs, *_ = env.step(EyeAction.S)
    assert obs.tolist() == [120.5, 95.0]
    with pytest.raises(ValueError, match=r"info\['pose'\]"):
        PoseObservation(gym.make("FrozenLake-v1"))


BAD = [
    ({"image": "/nonexistent/dir/photo.png"}, FileNotFoundError, r"/nonexistent/dir/photo\.png"),
    ({"image": "/"}, IsADirectoryError, r"flower.jpg'\]; '/' is a directory"),
    ({"image": [[1, 2], [3, 4]]}, TypeError, "image must be None, a path or a numpy array"),
    (
        {"image": np.zeros((4, 50, 50), np.uint8)},
        ValueError,
        r"image must have shape .*got \(4, 50, 50\)",
    ),
    ({"image": np.zeros((50, 50, 4), np.uint8)}, ValueError, r"image must have shape"),
    ({"image": np.zeros((50, 50), np.int64)}, ValueError, "image dtype must be uint8 or floating"),
    ({"image": np.full((50, 50), np.nan)}, ValueError, "NaN"),
    (
        {"image": np.full((50, 50), 2.0)},
        ValueError,
        r"values in \[0, 1\]; got values in \[2.0, 2.0\]",
    ),
    (
        {"image": _blob_image(20, 40, (20, 10), 5.0)},
        ValueError,
        r"eye_size must be an int in \[3, 20\]",
    ),
    ({"eye_size": 600}, ValueError, r"eye_size must be an int in \[3, 214\].*got 600"),
    ({"eye_size": 2.5}, ValueError, "eye_size must be an int"),
    ({"eye_size": 18, "sigma": 4.0}, ValueError, r"sigma must be in \(0, 2\.667\]"),
    ({"sigma": -1.0}, ValueError, "sigma must be a positive finite number"),
    (
        {"action_type": "discrete8"},
        ValueError,
        "action_type must be 'discrete16' or 'continuous'; got",
    ),
    ({"ballistic": True}, ValueError, "ballistic=True needs action_type='continuous'"),
    ({"ballistic": "yes"}, TypeError, "ballistic must be a bool"),
    ({"goal": "smallest"}, ValueError, r"goal must be 'largest' or an int in \[0, "),
    ({"goal": 10_000}, ValueError, r"goal must be 'largest' or an int in \[0, "),
    ({"step_size": 0}, ValueError, "step_size must be a positive finite number"),
    ({"step_size": "5"}, TypeError, "step_size must be a positive finite number; got '5'"),
    ({"goal_radius": -1}, ValueError, "goal_radius must be a positive finite number"),
    ({"max_steps": 0}, ValueError, r"max_steps must be an int >= 1"),
    ({"max_displacement": math.inf, "action_type": "continuous"}, ValueError, "max_displacement"),
    ({"merge_radius": 0}, ValueError, "merge_radius must be a positive"),
    ({"render_mode": "human"}, ValueError, "render_mode must be 'rgb_array' or None; got 'human'"),
    ({"render_scale": 0}, ValueError, "render_scale must be an int >= 1"),
    ({"image": np.full((50, 60), 128, np.uint8), "eye_size": 9}, ValueError, "image is constant"),
    (
        {"image": np.tile(np.arange(60, dtype=np.uint8), (50, 1)), "eye_size": 9},
        ValueError,
        "no perceptual goal",
    ),
]


@pytest.mark.parametrize(("kwargs", "error", "match"), BAD, ids=[m for _, _, m in BAD])
def test_bad_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        RovingEyeEnv(**kwargs)


def test_undecodable_image_file(tmp_path):
    path = tmp_path / "not-an-image.png"
    path.write_text("hello")
    with pytest.raises(ValueError, match="could not be decoded"):
        RovingEyeEnv(image=str(path))


def test_bad_starts_and_actions(env):
    h = env.image.shape[0]
    for start, match in [
        ((-1, 10), r"start must lie inside the image, 0 <= x <= 319"),
        ((10, h), r"0 <= y <= 213"),
        ((np.nan, 3), "start must be a finite"),
        ((1, 2, 3), "start must be a finite"),
        ("ab", "start must be a finite"),
    ]:
        with pytest.raises(ValueError, match=match):
            env.reset(options={"start": start})
    env.reset(seed=0)
    for action in (16, -1):
        with pytest.raises(ValueError, match=r"action must be an int in \[0, 15\]"):
            env.step(action)
    cont = RovingEyeEnv(action_type="continuous")
    cont.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be a finite array of shape \(2,\)"):
        cont.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="actions must be finite"):
        cont.motor_vectors([[np.inf, 0]])
