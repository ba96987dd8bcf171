import csv

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.logger import configure

from smembed import envs  # noqa: F401  (registers the ids)
from smembed.agents import LSPI
from smembed.embedding import evaluate
from smembed.embedding.callback import CSV_COLUMNS, SensorimotorEmbeddingCallback


def _read_scalars(folder, tag):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(folder), size_guidance={"scalars": 0, "images": 0})
    acc.Reload()
    return acc, [(e.step, e.value) for e in acc.Scalars(tag)]


def _csv_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_lspi_checkpoint_per_iteration_tensorboard_and_csv(tmp_path):
    env = gym.make("GridWorld-v0")
    model = LSPI("LinearQPolicy", env, seed=0, tensorboard_log=str(tmp_path / "tb"))
    cb = SensorimotorEmbeddingCallback(gym.make("GridWorld-v0"), log_path=tmp_path, seed=0)
    model.learn(5000, callback=cb, tb_log_name="run")
    rows = _csv_rows(tmp_path / "embedding.csv")
    steps = [int(r["timesteps"]) for r in rows]
    # one checkpoint before training and one per policy iteration, on a monotone axis
    assert steps == list(range(len(steps))) and len(steps) >= 3
    assert list(rows[0])[: len(CSV_COLUMNS) - 1] == list(CSV_COLUMNS[:-1])
    errors = [float(r["procrustes_error"]) for r in rows]
    optimality = [float(r["optimality"]) for r in rows]
    assert optimality[-1] > optimality[0] and errors[-1] < errors[0]
    acc, scalars = _read_scalars(tmp_path / "tb" / "run_1", "embedding/procrustes_error")
    assert [s for s, _ in scalars] == steps
    np.testing.assert_allclose([v for _, v in scalars], errors, rtol=1e-6)
    for tag in (
        "policy/optimality",
        "policy/success_rate",
        "embedding/weight_1",
        "embedding/negative_share",
        "embedding/eval_time",
        "train/iteration",
    ):
        assert tag in acc.Tags()["scalars"], tag
    assert {"figures/embedding", "figures/scree", "figures/error_vs_quality"} <= set(
        acc.Tags()["images"]
    )
    figures = {p.name for p in (tmp_path / "figures").iterdir()}
    assert {"embedding.png", "scree.png", "error_vs_quality.png"} <= figures
    assert cb.total_time > 0


def test_ppo_with_subproc_training_env(tmp_path):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    train_env = make_vec_env(
        "smembed.envs:GridWorld-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv
    )
    try:
        model = PPO("MlpPolicy", train_env, n_steps=64, batch_size=64, n_epochs=1, seed=0)
        cb = SensorimotorEmbeddingCallback(
            gym.make("GridWorld-v0"),
            eval_freq=32,
            n_eval_starts=20,
            log_path=tmp_path,
            log_figures=False,
            seed=0,
        )
        model.learn(256, callback=cb)
    finally:
        train_env.close()
    steps = [r["timesteps"] for r in cb.history]
    # PPO updates after its last rollout: the checkpoint due at 256 is taken after that update,
    # once (one row per timestep), and it measures the saved model on the same starts
    assert steps == [0, 64, 128, 192, 256]
    assert len(_csv_rows(tmp_path / "embedding.csv")) == 5
    final = evaluate(model, gym.make("GridWorld-v0"), cb.starts, **cb.eval_kwargs)
    assert cb.history[-1]["procrustes_error"] == final.procrustes_error
    assert all(r["n_points"] == 20 for r in cb.history)


class _Stuck:
    """A policy that never moves toward the goal: every trajectory is the same."""

    def predict(self, obs, state=None, episode_start=None, deterministic=False):
        return np.zeros(len(obs), dtype=np.int64), None


def test_poor_policy_is_logged_not_fatal(tmp_path):
    cb = SensorimotorEmbeddingCallback(
        gym.make("GridWorld-v0", layout=["...", "..G"]), log_path=tmp_path, log_figures=True
    )
    cb.init_callback(_FakeModel(_Stuck(), tmp_path))
    report = cb.checkpoint()
    row = cb.history[-1]
    assert row["success_rate"] == 0.0
    assert "no start reached the goal" in row["warnings"]
    # a report, not a failure: every trajectory is the same, so the error is 1 by definition
    assert report is not None and report.procrustes_error == 1.0
    assert "all trajectories identical" in row["warnings"] and cb.n_failed == 0
    assert _csv_rows(tmp_path / "embedding.csv")[0]["warnings"] == row["warnings"]


class _FakeModel:
    """Just what BaseCallback.init_callback needs, around a scripted policy."""

    def __init__(self, policy, folder):
        self._policy = policy
        self.num_timesteps = 0
        self._logger = configure(str(folder / "log"), ["csv"])

    def predict(self, *args, **kwargs):
        return self._policy.predict(*args, **kwargs)

    def get_env(self):
        return None

    @property
    def logger(self):
        return self._logger


def test_existing_csv_is_never_overwritten(tmp_path):
    (tmp_path / "embedding.csv").write_text("precious\n")
    cb = SensorimotorEmbeddingCallback(gym.make("GridWorld-v0"), log_path=tmp_path)
    assert cb.csv_path.name == "embedding_1.csv"
    assert (tmp_path / "embedding.csv").read_text() == "precious\n"


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"eval_freq": 0}, ValueError, "eval_freq must be an int >= 1 or None; got 0"),
        ({"eval_freq": True}, ValueError, "eval_freq must be an int >= 1 or None; got True"),
        (
            {"starts": [[0, 1]]},
            ValueError,
            r"starts must be an array .* n >= 3 \(n_components \+ 1\); got \(1, 2\)",
        ),
        ({"method": "sparse"}, ValueError, r"method must be one of 'auto', 'full'"),
        ({"landmark_method": "grid"}, ValueError, r"landmark_method must be 'maxmin' or 'random'"),
    ],
)
def test_bad_arguments(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        SensorimotorEmbeddingCallback(gym.make("GridWorld-v0"), **kwargs)


def test_env_without_protocol():
    with pytest.raises(ValueError, match="lacks motor_vectors, evaluation_starts"):
        SensorimotorEmbeddingCallback(gym.make("CartPole-v1"))


def test_zoo_style_construction_from_yaml(tmp_path):
    """rl-baselines3-zoo builds callbacks from YAML kwargs: the env comes as an id."""
    import yaml

    kwargs = yaml.safe_load(
        "eval_env: envs:GridWorld-v0\n"
        "eval_env_kwargs: {layout: barrier}\n"
        "eval_freq: 2\n"
        "n_eval_starts: 10\n"
        "log_figures: false\n"
    )
    cb = SensorimotorEmbeddingCallback(**kwargs)
    assert cb.eval_env.unwrapped.free.sum() == 92 and len(cb.starts) == 10
    model = LSPI("LinearQPolicy", gym.make("GridWorld-v0", layout="barrier"), seed=0)
    model.set_logger(configure(str(tmp_path / "zoo_run"), ["csv"]))
    model.learn(2000, callback=cb)
    # no log_path given: the CSV goes to the SB3 logger's folder
    assert (tmp_path / "zoo_run" / "embedding.csv").exists()
    with pytest.raises(ValueError, match="eval_env_kwargs only applies"):
        SensorimotorEmbeddingCallback(gym.make("GridWorld-v0"), eval_env_kwargs={"layout": "open"})


def test_figures_every_figure_freq_checkpoints_and_at_the_end(tmp_path):
    model = LSPI("LinearQPolicy", gym.make("GridWorld-v0"), seed=0)
    cb = SensorimotorEmbeddingCallback(
        gym.make("GridWorld-v0"), log_path=tmp_path, n_eval_starts=15, figure_freq=3, seed=0
    )
    model.learn(5000, callback=cb)
    steps = [r["timesteps"] for r in cb.history]
    drawn = sorted(int(p.stem.split("_")[1]) for p in (tmp_path / "figures").glob("embedding_*"))
    assert drawn == sorted({*steps[::3], steps[-1]})
    with pytest.raises(ValueError, match="figure_freq must be an int >= 1; got 0"):
        SensorimotorEmbeddingCallback(gym.make("GridWorld-v0"), figure_freq=0)


def test_final_model_of_off_policy_agent_is_measured(tmp_path):
    """DQN trains after the last callback call of a rollout: the end must measure again."""
    from stable_baselines3 import DQN

    model = DQN("MlpPolicy", gym.make("GridWorld-v0"), learning_starts=50, train_freq=4, seed=0)
    cb = SensorimotorEmbeddingCallback(
        gym.make("GridWorld-v0"), eval_freq=100, n_eval_starts=10, log_figures=False, seed=0
    )
    model.learn(200, callback=cb)
    steps = [r["timesteps"] for r in cb.history]
    assert steps == [0, 100, 200]  # the last row: after DQN's final gradient step, once
    final = evaluate(model, gym.make("GridWorld-v0"), cb.starts, **cb.eval_kwargs)
    last = cb.history[-1]
    assert (last["procrustes_error"], last["mean_length"]) == (
        final.procrustes_error,
        final.mean_length,
    )

    lspi = LSPI("LinearQPolicy", gym.make("GridWorld-v0"), seed=0)
    cb = SensorimotorEmbeddingCallback(gym.make("GridWorld-v0"), n_eval_starts=10, seed=0)
    lspi.learn(3000, callback=cb)
    steps = [r["timesteps"] for r in cb.history]
    assert len(steps) == len(set(steps))  # LSPI's last iteration was measured: no repeat


def test_csv_and_tensorboard_carry_every_measure_and_max_steps_caps_rollouts(tmp_path):
    from smembed.embedding.pipeline import MEASURES

    env = gym.make("GridWorld-v0")
    model = LSPI("LinearQPolicy", env, seed=0, tensorboard_log=str(tmp_path / "tb"))
    cb = SensorimotorEmbeddingCallback(
        gym.make("GridWorld-v0"), log_path=tmp_path, seed=0, max_steps=7, log_figures=False
    )
    model.learn(3000, callback=cb, tb_log_name="run")
    rows = _csv_rows(tmp_path / "embedding.csv")
    # Capped at 7 steps, starts farther than 7 moves from the goal never arrive.
    assert all(float(r["mean_length"]) <= 7 for r in rows)
    assert float(rows[-1]["coverage"]) < 1
    for m in MEASURES:
        assert m.name in rows[0], m.name
        if m.name == "landmark_spread":  # the full method (40 starts) has no landmark draws
            assert all(r[m.name] == "" for r in rows)
            continue
        _, scalars = _read_scalars(tmp_path / "tb" / "run_1", m.tag)
        logged = [float(r[m.name]) for r in rows if r[m.name] != ""]  # None: not computable
        assert len(logged) >= 2, m.name
        np.testing.assert_allclose([v for _, v in scalars], logged, rtol=1e-6)
    assert cb.last_report.coverage == pytest.approx(float(rows[-1]["coverage"]))
    with pytest.raises(ValueError, match="max_steps must be an int >= 1 or None; got 0"):
        SensorimotorEmbeddingCallback(gym.make("GridWorld-v0"), max_steps=0)


def test_landmark_checkpoints_above_the_threshold(tmp_path, monkeypatch):
    from smembed.embedding import pipeline
    from tests.embedding.helpers import GreedyPolicy

    monkeypatch.setattr(pipeline, "LANDMARK_ABOVE", 40)
    env = gym.make("GridWorld-v0", layout="four-rooms")
    cb = SensorimotorEmbeddingCallback(env, log_path=tmp_path, log_figures=False, n_landmarks=12)
    cb.init_callback(_FakeModel(GreedyPolicy(env), tmp_path))
    report = cb.checkpoint()
    assert report.mds == "landmark"
    assert "landmark MDS (method='auto' above 40 starts)" in cb.history[-1]["warnings"]
    assert report.landmark_spread is not None and len(report.landmark_errors) == 3
    assert cb.history[-1]["landmark_spread"] == pytest.approx(report.landmark_spread)


@pytest.mark.parametrize(
    ("algo", "kwargs", "total", "eval_freq"),
    [
        ("A2C", {}, 200, 10),  # issue 20: two rows at the final timestep
        ("PPO", {"n_steps": 64, "batch_size": 64, "n_epochs": 1}, 128, 32),
        ("DQN", {"learning_starts": 20, "train_freq": 4}, 120, 40),
        ("PPO", {"n_steps": 64, "batch_size": 64, "n_epochs": 1}, 100, 7),  # not a multiple
    ],
    ids=["a2c", "ppo", "dqn", "ppo-uneven"],
)
def test_one_row_per_timestep_and_the_last_is_the_final_policy(algo, kwargs, total, eval_freq):
    import stable_baselines3

    cls = getattr(stable_baselines3, algo)
    model = cls("MlpPolicy", gym.make("GridWorld-v0"), seed=0, device="cpu", **kwargs)
    cb = SensorimotorEmbeddingCallback(
        gym.make("GridWorld-v0"), eval_freq, n_eval_starts=10, log_figures=False, seed=0
    )
    model.learn(total, callback=cb)
    steps = [r["timesteps"] for r in cb.history]
    assert len(steps) == len(set(steps)) and steps == sorted(steps)
    assert steps[-1] == model.num_timesteps
    assert [r["checkpoint"] for r in cb.history] == list(range(len(steps)))
    final = evaluate(model, gym.make("GridWorld-v0"), cb.starts, **cb.eval_kwargs)
    assert cb.history[-1]["procrustes_error"] == final.procrustes_error
    assert cb.history[-1]["mean_length"] == final.mean_length


def test_a_step_measured_before_its_policy_changed_is_replaced_not_repeated(tmp_path):
    """A checkpoint taken, then the parameters change at the same step: one row, the new one."""
    import torch

    model = PPO("MlpPolicy", gym.make("GridWorld-v0"), n_steps=64, seed=0, device="cpu")
    cb = SensorimotorEmbeddingCallback(
        gym.make("GridWorld-v0"), n_eval_starts=10, log_path=tmp_path, log_figures=False, seed=0
    )
    model.set_logger(configure(str(tmp_path / "log"), ["csv"]))
    cb.init_callback(model)
    cb.checkpoint()
    with torch.no_grad():
        for p in model.policy.parameters():
            p.add_(1.0)
    cb._measure_final()
    assert [r["timesteps"] for r in cb.history] == [0]
    rows = _csv_rows(cb.csv_path)
    final = evaluate(model, gym.make("GridWorld-v0"), cb.starts, **cb.eval_kwargs)
    assert len(rows) == 1 and float(rows[0]["procrustes_error"]) == pytest.approx(
        final.procrustes_error
    )
