"""rl-baselines3-zoo round trips (the real rl_zoo3), zoo keys in smembed train, plug-ins."""

import csv
import sys
import textwrap

import gymnasium as gym
import pytest
import yaml

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.agents import LSPI
from smembed.benchmarks.cli import main as cli
from smembed.benchmarks.cli import zoo
from smembed.benchmarks.train import TrainConfig, prepare, resolve
from smembed.embedding import evaluate
from smembed.embedding.callback import checkpoint_every
from smembed.embedding.protocol import draw_starts

# A world made up for these tests, not a default layout.
LAYOUT = ["......", ".##...", "......", "...#G.", "......"]
N_FREE = sum(row.count(".") for row in LAYOUT)


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def _train(tmp_path, *args):
    flags = ["-f", str(tmp_path / "logs"), "-tb", "", "--no-figures", "--verbose", "0"]
    assert cli(["train", *args, *flags]) == 0
    return tmp_path / "logs"


def test_zoo_train_with_our_callback_measures_the_layout_it_trains_on(tmp_path):
    conf = tmp_path / "ppo.yml"
    conf.write_text(
        textwrap.dedent(
            f"""\
            GridWorld-v0:
              n_timesteps: 128
              policy: MlpPolicy
              n_steps: 64
              batch_size: 64
              n_epochs: 1
              callback:
                - smembed.embedding.callback.SensorimotorEmbeddingCallback:
                    eval_freq: 64
                    log_figures: false
                    log_path: {tmp_path / "embedding"}
            """
        )
    )
    zoo.main(
        [
            "train", "--algo", "ppo", "--env", "GridWorld-v0", "-conf", str(conf),
            "-f", str(tmp_path / "logs"), "--eval-freq", "-1", "--seed", "0",
            "--env-kwargs", f"layout:{LAYOUT!r}", "obs_type:'onehot'",
        ]
    )  # fmt: skip
    rows = _rows(tmp_path / "embedding" / "embedding.csv")
    assert len(rows) >= 2 and {int(r["n_points"]) for r in rows} == {N_FREE}


def test_zoo_enjoy_loads_a_smembed_run_with_its_kwargs_and_statistics(tmp_path, capsys):
    conf = tmp_path / "mine.yml"
    conf.write_text("default:\n  normalize: true\n  n_steps: 64\n  batch_size: 64\n  n_epochs: 1\n")
    logs = _train(
        tmp_path, "--algo", "ppo", "-n", "128", "-conf", str(conf),
        "--env-kwargs", f"layout:{LAYOUT!r}", "obs_type:onehot",
    )  # fmt: skip
    run = logs / "ppo" / "GridWorld-v0_1"
    params = run / "GridWorld-v0"
    assert {p.name for p in params.iterdir()} >= {"config.yml", "args.yml", "vecnormalize.pkl"}
    assert yaml.safe_load((params / "args.yml").read_text())["env_kwargs"]["layout"] == LAYOUT
    assert yaml.safe_load((params / "config.yml").read_text())["normalize"] is True
    capsys.readouterr()
    # The onehot observation of another layout has another size: enjoy only runs with the
    # run's own kwargs, and it loads the saved VecNormalize statistics.
    zoo.main(
        ["enjoy", "--algo", "ppo", "--env", "GridWorld-v0", "-f", str(logs), "-n", "40",
         "--no-render", "--deterministic"]
    )  # fmt: skip
    out = capsys.readouterr().out
    assert "Loading running average" in out and f"Loading {run / 'GridWorld-v0.zip'}" in out


def test_lspi_trains_and_enjoys_through_the_entry_point(tmp_path, capsys):
    logs = str(tmp_path / "logs")
    zoo.main(["train", "--algo", "lspi", "--env", "GridWorld-v0", "-f", logs, "-n", "2000",
              "--eval-freq", "-1"])  # fmt: skip
    assert (tmp_path / "logs" / "lspi" / "GridWorld-v0_1" / "GridWorld-v0.zip").is_file()
    capsys.readouterr()
    zoo.main(["enjoy", "--algo", "lspi", "--env", "GridWorld-v0", "-f", logs, "-n", "100",
              "--no-render"])  # fmt: skip
    out = capsys.readouterr().out
    rate = float(out.split("Success rate:")[1].split("%")[0])
    # The saved greedy policy reaches the goal from every start (measured here), so every
    # episode of the zoo's rollouts must reach it too: an enjoy that loaded another (say, an
    # untrained) policy, or rollouts cut at the step cap, would fall below 100%.
    model = LSPI.load(tmp_path / "logs" / "lspi" / "GridWorld-v0_1" / "GridWorld-v0.zip")
    assert evaluate(model, gym.make("GridWorld-v0")).success_rate == 1.0
    assert rate == 100.0


def test_the_default_lspi_conf_is_ours_unless_given():
    argv = zoo.zoo_argv("train", ["--algo", "lspi", "--env", "GridWorld-v0"])
    assert argv[-2] == "-conf" and argv[-1].endswith("hyperparams/lspi.yml")
    assert "-conf" not in zoo.zoo_argv("train", ["--algo", "ppo"])
    assert zoo.zoo_argv("train", ["--algo", "lspi", "-conf", "x.yml"]).count("-conf") == 1


@pytest.mark.parametrize(
    ("hyperparams", "match"),
    [
        (
            {"normalise": True},
            r"hyperparams must be names of PPO's hyperparameters or zoo keys.*'normalise'.*"
            r"'normalize'",
        ),
        ({"normalize": "yes"}, "normalize must be true, false or a dict"),
        ({"frame_stack": 0}, "frame_stack must be an int >= 1; got 0"),
        ({"env_wrapper": "no.such.Wrapper"}, "env_wrapper: cannot import 'no.such.Wrapper'"),
        ({"learning_rate": "cos_0.1"}, "learning_rate must be a positive finite number"),
        ({"learning_rate": "lin_fast"}, "learning_rate must be a number or 'lin_<number>'"),
    ],
)
def test_bad_zoo_keys_are_one_error_before_anything_is_written(tmp_path, hyperparams, match):
    cfg = TrainConfig(algo="ppo", hyperparams=hyperparams, log_folder=str(tmp_path))
    with pytest.raises(ValueError, match=match):
        prepare(cfg)
    assert not any(tmp_path.iterdir())


def test_lspi_refuses_vecenv_keys_and_a_missing_conf_file(tmp_path):
    with pytest.raises(ValueError, match="normalize is not supported with lspi"):
        resolve(TrainConfig(hyperparams={"normalize": True}))
    with pytest.raises(ValueError, match="-conf must be an existing YAML file"):
        resolve(TrainConfig(conf_file=str(tmp_path / "none.yml")))


def test_zoo_keys_resolve_safely():
    s = resolve(
        TrainConfig(
            algo="ppo",
            hyperparams={
                "learning_rate": "lin_0.001",
                "normalize": {"norm_obs": True, "norm_reward": False},
                "frame_stack": 2,
                "gamma": 0.9,
                "callback": [{"stable_baselines3.common.callbacks.StopTrainingOnMaxEpisodes": {
                    "max_episodes": 5}}],
            },
        )
    )  # fmt: skip
    lr = s.hyperparams["learning_rate"]
    assert lr(1.0) == pytest.approx(0.001) and lr(0.5) == pytest.approx(0.0005)
    assert s.zoo.normalize == {"norm_obs": True, "norm_reward": False, "gamma": 0.9}
    assert s.zoo.frame_stack == 2 and s.zoo.callbacks[0][1] == {"max_episodes": 5}


def test_frozen_lake_recipe_trains_with_lspi_and_no_user_code(tmp_path):
    logs = _train(tmp_path, "--algo", "lspi", "--env", "SensorimotorFrozenLake-v1", "-n", "3000")
    rows = _rows(logs / "lspi" / "SensorimotorFrozenLake-v1_1" / "embedding.csv")
    assert int(rows[-1]["n_points"]) == 11 and float(rows[-1]["success_rate"]) == 1.0
    assert float(rows[-1]["optimality"]) == 1.0  # tabular LSPI on a deterministic lake


def test_minigrid_recipe_trains_with_ppo_and_no_user_code(tmp_path):
    logs = _train(
        tmp_path, "--algo", "ppo", "--env", "SensorimotorMiniGrid-Empty-8x8-v0", "-n", "64",
        "-params", "n_steps:32", "batch_size:32", "n_epochs:1", "--n-eval-starts", "4",
    )  # fmt: skip
    rows = _rows(logs / "ppo" / "SensorimotorMiniGrid-Empty-8x8-v0_1" / "embedding.csv")
    # Every checkpoint of the schedule is a measurement of the recipe's starts (all its free
    # cells: it does not draw --n-eval-starts of them). A failed one is also a row with a
    # procrustes_error (1.0), but with no n_points and "embedding failed" in its warnings.
    assert [int(r["timesteps"]) for r in rows] == [*range(0, 64, checkpoint_every(64)), 64]
    from smembed.embedding import recipes  # noqa: F401  (registers the recipes' ids)

    n_starts = len(draw_starts(gym.make("SensorimotorMiniGrid-Empty-8x8-v0")))
    for r in rows:
        assert int(r["n_points"]) == n_starts and "embedding failed" not in r["warnings"]
        assert 0.0 <= float(r["procrustes_error"]) <= 1.0


def test_a_plugin_is_found_in_the_current_folder(tmp_path, monkeypatch):
    (tmp_path / "my_plugin_algo.py").write_text(
        "from smembed.examples.tabular_q import TabularQLearning\n\n\n"
        "class MyQ(TabularQLearning):\n    pass\n"
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    logs = _train(tmp_path, "--algo", "my_plugin_algo:MyQ", "-n", "2000")
    run = logs / "myq" / "GridWorld-v0_1"
    # The plug-in (not a registry name) trained, and was measured on the schedule over its
    # budget on every start of the default world: a run that stopped early, measured another
    # world or recorded another algorithm fails here (an existing file alone would not).
    assert yaml.safe_load((run / "config.yml").read_text())["algo"] == "my_plugin_algo:MyQ"
    rows = _rows(run / "embedding.csv")
    every = checkpoint_every(2000)
    assert [int(r["timesteps"]) for r in rows] == list(range(0, 2001, every))
    n_starts = len(draw_starts(gym.make("GridWorld-v0")))
    assert {int(r["n_points"]) for r in rows} == {n_starts}


def test_the_readme_plugin_command_works_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no examples/ here: the example ships inside the package
    from smembed.examples.tabular_q import TabularQLearning

    logs = _train(tmp_path, "--algo", "smembed.examples.tabular_q:TabularQLearning", "-n", "2000")
    run = logs / "tabularqlearning" / "GridWorld-v0_1"
    # The saved model is the policy the last checkpoint measured: measured again on the same
    # starts it gives the same numbers. A model saved before training (an all-zero table, one
    # action everywhere) or another run's would not.
    model = TabularQLearning.load(run / "GridWorld-v0.zip", device="cpu")
    assert model.policy.q.abs().sum() > 0
    env = gym.make("GridWorld-v0")
    report = evaluate(model, env, draw_starts(env, None, 0), seed=0)
    last = _rows(run / "embedding.csv")[-1]
    assert int(last["timesteps"]) == 2000
    assert report.procrustes_error == pytest.approx(float(last["procrustes_error"]), abs=1e-9)
    assert report.success_rate == pytest.approx(float(last["success_rate"]), abs=1e-12)


def _doc_blocks(lang):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "zoo.md").read_text()
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def test_the_documented_normalize_example_runs_with_one_row_per_timestep(tmp_path):
    import shlex

    entry = yaml.safe_load(_doc_blocks("yaml")[0])["GridWorld-v0"]
    assert entry["normalize"] is True
    entry["callback"][0]["smembed.embedding.callback.SensorimotorEmbeddingCallback"].update(
        log_figures=False, log_path=str(tmp_path / "embedding")
    )
    conf = tmp_path / "ppo.yml"
    conf.write_text(yaml.safe_dump({"GridWorld-v0": entry}))
    command = next(b for b in _doc_blocks("bash") if "rl_zoo3.train" in b)
    args = shlex.split(command.replace("\\\n", " "))[3:]  # after python -m rl_zoo3.train
    args[args.index("-conf") + 1] = str(conf)
    args[args.index("-tb") + 1] = str(tmp_path / "runs")
    args[args.index("--gym-packages") : args.index("--gym-packages") + 2] = []  # zoo.main's own
    zoo.main(["train", *args, "-n", "2048", "-f", str(tmp_path / "logs"), "--seed", "0"])
    steps = [int(r["timesteps"]) for r in _rows(tmp_path / "embedding" / "embedding.csv")]
    assert steps == sorted(set(steps)) and steps[-1] == 2048  # PPO's one rollout, measured once


@pytest.mark.parametrize(
    ("env_kwargs", "fix"),
    [((), "set env_kwargs obs_type: onehot"), (("obs_type:onehot",), None)],
    ids=["discrete", "onehot"],
)
def test_normalize_on_a_discrete_observation_says_what_to_set(tmp_path, capsys, env_kwargs, fix):
    args = ["train", "--algo", "ppo", "-n", "64", "-params", "normalize:True", "n_steps:64"]
    args += ["batch_size:64", "n_epochs:1", "--env-kwargs", f"layout:{LAYOUT!r}", *env_kwargs]
    args += ["-f", str(tmp_path / "logs"), "-tb", "", "--no-figures", "--verbose", "0"]
    code = cli(args)
    if fix is None:
        assert code == 0
        return
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and fix in err[0] and "Discrete" in err[0]
    assert not (tmp_path / "logs").exists()  # refused before anything is written
