import csv
import subprocess
import sys

import numpy as np
import pytest
import yaml

from smembed.benchmarks.cli import main as cli
from smembed.benchmarks.train import (
    TrainConfig,
    load_hyperparams,
    parse_key_values,
    parse_value,
    prepare,
)


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("0.99", 0.99),
        ("[64, 64]", [64, 64]),
        ("'barrier'", "barrier"),
        ("barrier", "barrier"),
        ("True", True),
        ("dict(net_arch=[32], ortho_init=False)", {"net_arch": [32], "ortho_init": False}),
        ("{'a': (1, 2)}", {"a": (1, 2)}),
        ("four-rooms", "four-rooms"),
        ("/tmp/eye.png", "/tmp/eye.png"),
    ],
)
def test_parse_value_is_safe(text, value):
    assert parse_value(text) == value


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("0.9.9", "gamma: '0.9.9' is neither a Python literal nor a bare word"),
        ("dict(net_arch=[64], activation_fn=nn.Softmax)", "nn.Softmax is not allowed"),
        ("__import__('os').system('echo hi')", "is neither a Python literal"),
        ("[1, 2", "is neither a Python literal"),
        ("nn.Softmax", "nn.Softmax is not allowed"),
    ],
)
def test_malformed_values_are_errors_naming_the_key(text, match):
    with pytest.raises(ValueError, match=match):
        parse_value(text, key="gamma")


def test_parse_activation_names():
    import torch.nn as nn

    assert parse_value("dict(activation_fn=nn.Tanh)") == {"activation_fn": nn.Tanh}
    assert parse_value("os.system") == "os.system"  # a bare word: not resolved, kept as text


def test_parse_key_values():
    assert parse_key_values(["layout:'barrier'", "n_actions:8"], "--env-kwargs") == {
        "layout": "barrier",
        "n_actions": 8,
    }
    with pytest.raises(ValueError, match="--env-kwargs takes key:value pairs; got 'layout'"):
        parse_key_values(["layout"], "--env-kwargs")


def test_hyperparams_files_are_zoo_format():
    hp = load_hyperparams("ppo", "GridWorld-v0")
    assert hp["policy"] == "MlpPolicy" and hp["n_timesteps"] > 0
    assert load_hyperparams("ppo", "SomethingElse-v0") == load_hyperparams("ppo", "default")
    assert load_hyperparams("lspi", "GridWorld-v0")["policy"] == "LinearQPolicy"


@pytest.mark.parametrize(
    ("algo", "extra"),
    [
        ("lspi", ["-n", "3000"]),
        ("dqn", ["-n", "400", "-params", "learning_starts:100"]),
        ("ppo", ["-n", "512", "-params", "n_steps:64", "batch_size:64", "n_epochs:1"]),
    ],
)
def test_train_end_to_end_gridworld(tmp_path, capsys, algo, extra):
    tb = tmp_path / "tb"
    code = cli(
        [
            "train",
            "--algo",
            algo,
            "-f",
            str(tmp_path),
            "-tb",
            str(tb),
            "--seed",
            "1",
            "--n-eval-starts",
            "30",
            *extra,
        ]
    )
    assert code == 0
    run = tmp_path / algo / "GridWorld-v0_1"
    out = capsys.readouterr().out
    assert "checkpoint  timesteps   error" in out and f"tensorboard --logdir {tb}" in out
    assert (run / "GridWorld-v0.zip").exists()
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["algo"] == algo and config["seed"] == 1
    rows = _rows(run / "embedding.csv")
    assert len(rows) >= 2 and all(r["n_points"] == "30" for r in rows)
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (event_dir,) = tb.iterdir()
    acc = EventAccumulator(str(event_dir), size_guidance={"scalars": 0})
    acc.Reload()
    steps = [e.step for e in acc.Scalars("embedding/procrustes_error")]
    assert steps == [int(r["timesteps"]) for r in rows] and len(steps) >= 2
    assert (run / "figures" / "error_vs_quality.png").exists()


def test_second_run_gets_a_new_folder(tmp_path):
    for _ in range(2):
        cli(
            [
                "train",
                "-n",
                "2000",
                "-f",
                str(tmp_path),
                "-tb",
                "",
                "--no-figures",
                "--verbose",
                "0",
            ]
        )
    assert sorted(p.name for p in (tmp_path / "lspi").iterdir()) == [
        "GridWorld-v0_1",
        "GridWorld-v0_2",
    ]


def test_plugin_algorithm_trains(tmp_path):
    code = cli(
        [
            "train",
            "--algo",
            "smembed.examples.tabular_q:TabularQLearning",
            "-n",
            "3000",
            "-f",
            str(tmp_path),
            "-tb",
            "",
            "--no-figures",
            "--verbose",
            "0",
        ]
    )
    assert code == 0
    rows = _rows(tmp_path / "tabularqlearning" / "GridWorld-v0_1" / "embedding.csv")
    assert float(rows[-1]["success_rate"]) > float(rows[0]["success_rate"])


def test_interrupt_saves_model_and_keeps_csv(tmp_path):
    from stable_baselines3.common.callbacks import BaseCallback

    class Interrupt(BaseCallback):
        def _on_step(self):
            if self.n_calls == 3:
                raise KeyboardInterrupt
            return True

    prepared = prepare(
        TrainConfig(
            n_timesteps=3000,
            log_folder=str(tmp_path),
            tensorboard_log=None,
            figures=False,
            verbose=0,
        )
    )
    prepared.callbacks.append(Interrupt())
    result = prepared.train()
    assert result["interrupted"] and result["model_path"].exists()
    assert (result["status"], result["exit_code"]) == ("interrupted", 130)
    rows = _rows(result["csv_path"])
    assert [int(r["timesteps"]) for r in rows] == [0, 1, 2, 3]


@pytest.mark.parametrize("algo", ["qrdqn", "ppo_lstm"])
def test_sb3_contrib_algorithms_train(tmp_path, algo):
    pytest.importorskip("sb3_contrib")
    params = {"qrdqn": ["learning_starts:100"], "ppo_lstm": ["n_steps:64", "batch_size:64"]}[algo]
    code = cli(
        [
            "train",
            "--algo",
            algo,
            "-n",
            "256",
            "-f",
            str(tmp_path),
            "-tb",
            "",
            "--no-figures",
            "--verbose",
            "0",
            "--n-eval-starts",
            "20",
            "-params",
            *params,
        ]
    )
    assert code == 0
    rows = _rows(tmp_path / algo / "GridWorld-v0_1" / "embedding.csv")
    assert len(rows) >= 2 and rows[-1]["n_points"] == "20"


def test_env_module_id_is_imported_by_subprocess_workers_too(tmp_path):
    """``--env module:Id`` with a module in the current folder and ``--vec-env subproc``."""
    (tmp_path / "mygrid.py").write_text(
        "import gymnasium as gym\n\n"
        'gym.register("MyGrid-v0", entry_point="smembed.envs.grid_world:GridWorldEnv",\n'
        '             kwargs={"layout": ["G...", ".#..", "...."]}, max_episode_steps=30)\n'
    )
    argv = [
        "train", "--algo", "ppo", "--env", "mygrid:MyGrid-v0", "-n", "64", "--vec-env",
        "subproc", "-params", "n_envs:2", "n_steps:32", "batch_size:32", "--no-figures",
        "-f", "logs", "-tb", "tb",
    ]  # fmt: skip
    out = subprocess.run(
        [sys.executable, "-m", "smembed.benchmarks", *argv],
        cwd=tmp_path, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    rows = (tmp_path / "logs" / "ppo" / "MyGrid-v0_1" / "embedding.csv").read_text().splitlines()
    assert len(rows) >= 3 and rows[0].startswith("checkpoint,")


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_train_on_the_point_maze_is_a_one_liner(tmp_path, algo):
    """``smembed train --env SensorimotorPointMaze-UMaze-v3 --algo sac`` (the maze extra)."""
    env = "SensorimotorPointMaze-UMaze-v3"
    hp = load_hyperparams(algo, env)
    # the Dict observation flattened for n-step returns, the -1/0 reward (the file says why)
    assert hp["policy"] == "MlpPolicy" and hp["n_steps"] > 1
    argv = ["train", "--env", env, "--algo", algo, "-f", str(tmp_path), "-tb", ""]
    tiny = ["-n", "120", "--n-eval-starts", "4", "--eval-max-steps", "20", "--no-figures"]
    assert cli([*argv, *tiny, "-params", "learning_starts:50", "--verbose", "0"]) == 0
    run = tmp_path / algo / f"{env}_1"
    assert (run / f"{env}.zip").exists() and len(_rows(run / "embedding.csv")) >= 2
    from stable_baselines3.common.buffers import NStepReplayBuffer

    from smembed.benchmarks.train import TrainConfig, prepare

    model = prepare(TrainConfig(algo=algo, env=env, log_folder=str(tmp_path / "b"),
                                tensorboard_log=None, verbose=0)).model  # fmt: skip
    assert isinstance(model.replay_buffer, NStepReplayBuffer)
    assert model.observation_space.shape == (8,)  # observation, achieved and desired goal
    model.env.reset()
    _, reward, done, _ = model.env.step(np.zeros((1, 2), dtype=np.float32))
    assert not done[0] and reward[0] == -1.0  # off the goal: the step's cost, not the env's 0
    if algo == "td3":  # the zoo's noise_type / noise_std became TD3's Gaussian action noise
        from stable_baselines3 import TD3
        from stable_baselines3.common.noise import NormalActionNoise

        assert isinstance(model, TD3) and isinstance(model.action_noise, NormalActionNoise)
        np.testing.assert_array_equal(model.action_noise._sigma, [0.3, 0.3])


def test_zoo_noise_keys_are_checked():
    from smembed.benchmarks.train.zoo_keys import resolve_zoo_keys

    with pytest.raises(ValueError, match="noise_type must be one of"):
        resolve_zoo_keys({"noise_type": "pink", "noise_std": 0.1}, batch=False, algo="td3")
    with pytest.raises(ValueError, match="noise_std must be a number > 0"):
        resolve_zoo_keys({"noise_type": "normal"}, batch=False, algo="td3")
    keys = resolve_zoo_keys({"noise_type": "normal", "noise_std": 0.2}, batch=False, algo="td3")
    assert keys.noise == ("normal", 0.2)
