"""The callback measures the policy that was trained: env rebuilt from training, VecEnv wrappers
repeated, VecNormalize statistics synced, spaces checked before training."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

from smembed.embedding import evaluate
from smembed.embedding.callback import SensorimotorEmbeddingCallback

# A world made up for these tests (not a default layout): 6 x 5, two walls, goal off-corner.
LAYOUT = ["......", ".##...", "......", "...#G.", "......"]
KWARGS = {"layout": LAYOUT, "obs_type": "onehot"}
N_FREE = sum(row.count(".") for row in LAYOUT)


def _ppo(venv, **kwargs):
    return PPO(
        "MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu", **kwargs
    )


def test_the_eval_env_is_rebuilt_from_the_training_env_with_its_kwargs(tmp_path):
    venv = make_vec_env("smembed.envs:GridWorld-v0", n_envs=2, seed=0, env_kwargs=KWARGS)
    model = _ppo(venv)
    cb = SensorimotorEmbeddingCallback(eval_freq=16, log_path=tmp_path, log_figures=False, seed=0)
    model.learn(64, callback=cb)
    assert cb.eval_env.unwrapped.spec.kwargs["layout"] == LAYOUT
    assert len(cb.starts) == N_FREE  # the made-up world's free cells, not the default 99
    assert len(cb.history) >= 2 and all(r["n_points"] == N_FREE for r in cb.history)


def test_spaces_that_differ_are_refused_before_training(tmp_path):
    venv = make_vec_env("smembed.envs:GridWorld-v0", n_envs=1, seed=0, env_kwargs=KWARGS)
    model = _ppo(venv)
    other = gym.make("smembed.envs:GridWorld-v0", layout=LAYOUT)  # index observations
    cb = SensorimotorEmbeddingCallback(other, log_path=tmp_path, log_figures=False)
    with pytest.raises(ValueError, match="eval_env's observation_space must be the model's Box"):
        model.learn(64, callback=cb)
    assert model.num_timesteps == 0 and not (tmp_path / "embedding.csv").exists()


class _HandNormalized:
    """The model behind VecNormalize statistics applied by hand (SB3's documented formula)."""

    def __init__(self, model, mean, var, clip, epsilon):
        self.model, self.mean, self.var, self.clip, self.eps = model, mean, var, clip, epsilon

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.clip(
            (observation - self.mean) / np.sqrt(self.var + self.eps), -self.clip, self.clip
        )
        return self.model.predict(obs.astype(np.float32), deterministic=deterministic)


def test_a_measurement_under_vecnormalize_equals_the_saved_statistics_applied_by_hand(tmp_path):
    venv = VecNormalize(
        make_vec_env("smembed.envs:GridWorld-v0", n_envs=2, seed=0, env_kwargs=KWARGS),
        gamma=0.9,
    )
    model = _ppo(venv, gamma=0.9)
    cb = SensorimotorEmbeddingCallback(log_path=tmp_path, eval_freq=32, log_figures=False, seed=3)
    model.learn(192, callback=cb)
    venv.save(tmp_path / "vecnormalize.pkl")
    saved = VecNormalize.load(
        str(tmp_path / "vecnormalize.pkl"),
        make_vec_env("smembed.envs:GridWorld-v0", env_kwargs=KWARGS),
    )
    assert saved.obs_rms.count > 192  # statistics moved during training: there is something to sync
    hand = _HandNormalized(
        model, saved.obs_rms.mean, saved.obs_rms.var, saved.clip_obs, saved.epsilon
    )
    raw_env = gym.make("smembed.envs:GridWorld-v0", **KWARGS)
    by_hand = evaluate(hand, raw_env, cb.starts, seed=3)
    measured = cb.last_report
    assert measured is not None
    for a, b in zip(measured.trajectories.actions, by_hand.trajectories.actions, strict=True):
        np.testing.assert_array_equal(a[0], b[0])
    assert measured.procrustes_error == pytest.approx(by_hand.procrustes_error, abs=1e-12)


def test_frame_stacked_training_is_measured_on_stacked_observations(tmp_path):
    venv = VecFrameStack(
        make_vec_env("smembed.envs:GridWorld-v0", n_envs=2, seed=0, env_kwargs=KWARGS), n_stack=3
    )
    model = _ppo(venv)
    cb = SensorimotorEmbeddingCallback(log_path=tmp_path, eval_freq=32, log_figures=False)
    model.learn(64, callback=cb)
    assert cb.eval_env.observation_space == model.observation_space
    obs, _ = cb.eval_env.reset(options={"start": cb.starts[0]})
    n = model.observation_space.shape[0] // 3
    np.testing.assert_array_equal(
        obs[: 2 * n], 0.0
    )  # zeros before the first frame, as VecFrameStack
    assert obs[2 * n :].sum() == 1.0
    assert all(r["warnings"].find("embedding failed") < 0 for r in cb.history)


def test_an_image_recipe_is_measured_through_sb3s_transpose(tmp_path):
    from smembed.embedding import recipes  # noqa: F401  (registers the ids)

    venv = make_vec_env("SensorimotorMiniGrid-Empty-8x8-v0", n_envs=1, seed=0)
    model = _ppo(venv)  # SB3 wraps channel-last images in VecTransposeImage
    starts = [(1, 1, 0), (6, 1, 1), (1, 6, 0), (3, 4, 2), (5, 5, 3)]
    cb = SensorimotorEmbeddingCallback(
        starts=starts, log_path=tmp_path, eval_freq=64, log_figures=False
    )
    model.learn(32, callback=cb)
    assert cb.eval_env.observation_space.shape == (3, 8, 8) == model.observation_space.shape
    assert cb.last_report is not None and cb.last_report.n_points == 5


@pytest.mark.parametrize(
    ("normalize", "mirror"),
    [(False, "_Transpose"), (True, "_Normalize")],
    ids=["transpose", "normalize"],
)
def test_the_mirrored_eval_env_rolls_out_batched_with_the_copies_trajectories(normalize, mirror):
    """SB3 wraps RovingEye's image in VecTransposeImage (not after VecNormalize, whose float
    observation is no image): the mirrored eval env keeps the batch path, same trajectories."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    from smembed.embedding.eval_env import env_from_training, mirror_vec_wrappers
    from smembed.embedding.protocol import check_sensorimotor_env
    from smembed.embedding.rollouts import _batch_chain, rollout

    train = make_vec_env("smembed.envs:RovingEye-v0", n_envs=1, seed=0)
    if normalize:
        train = VecNormalize(train, norm_reward=False)
        train.obs_rms.mean[:] = 40.0  # statistics that change the observation
    model = PPO("MlpPolicy", train, n_steps=32, batch_size=32, seed=0, device="cpu")
    env = mirror_vec_wrappers(env_from_training(model.get_env()), model.get_env())
    chain = _batch_chain(env, check_sensorimotor_env(env))
    assert [type(f.__self__).__name__ for f in chain] == [mirror]
    starts = check_sensorimotor_env(env).evaluation_starts(12, rng=np.random.default_rng(0))
    batched = rollout(model, env, starts, seed=0, max_steps=15)
    copies = rollout(model, env, starts, seed=0, max_steps=15, batch=False)
    for a, b in zip(batched.actions, copies.actions, strict=True):
        np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(batched.lengths, copies.lengths)
