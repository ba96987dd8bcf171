import csv
import subprocess
import sys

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
