"""``smembed train`` on bad input, signals, degenerate policies and shared folders (issue 13).

Bad input runs ``smembed.benchmarks.cli.main`` in-process (fast); signals need a real process.
"""

import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from smembed.benchmarks.cli import main as cli
from smembed.benchmarks.train import STATUS_FILE, parse_value

QUIET = ["--no-figures", "--verbose", "0"]


CASES = [
    # (extra argv, message fragment)
    (["--distance", "foo"], "--distance must be one of 'dtw'"),
    (["--n-eval-starts", "2"], "--n-eval-starts must be an int >= 3 or None; got 2"),
    (["--n-eval-starts", "100000"], r"--n-eval-starts must be an int in [1, 99]; got 100000"),
    (["-params", "gamma:0.9.9"], "-params gamma: '0.9.9' is neither a Python literal"),
    (
        ["--algo", "ppo", "-params", "policy_kwargs:dict(net_arch=[64], activation_fn=nn.Softmax)"],
        "nn.Softmax is not allowed",
    ),
    (
        ["--algo", "ppo", "-params", "learning_rate:fast"],
        "-params learning_rate must be a positive",
    ),
    (["--algo", "ppo", "-params", "n_envs:0"], "-params n_envs must be an int >= 1; got 0"),
    (["-params", "n_timesteps:abc"], "-params n_timesteps must be an int >= 1; got 'abc'"),
    (["--algo", "dqn", "-params", "gama:0.9"], "Did you mean 'gamma'?"),
    (["--env-kwargs", "layout:42"], "--env-kwargs layout must be one of ['barrier'"),
    (["--env-kwargs", "layout:['G']"], "a free cell besides the goal"),
    (["--env-kwargs", "n_actions:4.0"], "--env-kwargs n_actions must be 4 or 8; got 4.0"),
    (
        ["--env", "RovingEye-v0", "--env-kwargs", "image:/nonexistent.png"],
        "no file '/nonexistent.png'",
    ),
    (["--device", "cuda:7"], "--device must be a device this machine has (cpu"),
    (["--device", "gpu"], "--device must be a torch device"),
    (["--algo", "ppp"], "Did you mean 'ppo'"),
    (["--env", "GridWorld-v1"], "Did you mean 'GridWorld-v0'"),
    (["--algo", "sac"], "cannot act in GridWorld-v0's action space"),
    (["--env", "RovingEyeBallistic-v0"], "'lspi' cannot act in RovingEyeBallistic-v0's action"),
    (["--eval-freq", "0"], "--eval-freq must be an int >= 1 or None; got 0"),
    (["-n", "0"], "--n-timesteps must be an int >= 1 or None; got 0"),
    (["-params", "gamma"], "takes key:value pairs"),
    (["--distance", "frechet"], "'erp-cut', 'twed-cut'; got 'frechet'"),
    (["--eval-max-steps", "0"], "--eval-max-steps must be an int >= 1 or None; got 0"),
    (["-conf", "/"], "-conf must be an existing YAML file; got '/' (a directory)"),
    (
        ["--env", "RovingEye-v0", "--env-kwargs", "image:/"],
        "flower.jpg']; '/' is a directory",
    ),
]


@pytest.mark.parametrize(("argv", "fragment"), CASES, ids=[" ".join(c[0]) for c in CASES])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, argv, fragment):
    code = cli(["train", "-f", str(tmp_path / "logs"), "-tb", str(tmp_path / "tb"), *argv])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("smembed: error: ") and err.count("\n") == 1, err
    assert fragment in err, err
    assert "Traceback" not in err
    assert not (tmp_path / "logs").exists() and not (tmp_path / "tb").exists()


def test_a_conf_file_of_random_bytes_names_the_flag_and_the_file(tmp_path, capsys):
    junk = tmp_path / "junk.yml"
    junk.write_bytes(np.random.default_rng(0).bytes(10 * 2**20))  # 10 MB, as in issue 20
    code = cli(["train", "-f", str(tmp_path / "logs"), "-conf", str(junk), *QUIET])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert f"-conf {junk} must be a YAML file; byte " in err and "is not UTF-8 text" in err
    assert not (tmp_path / "logs").exists()


def test_reproduce_outside_a_checkout_and_into_a_file_are_one_line_errors(tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert cli(["reproduce", "readme", "--readme", str(tmp_path / "README.md")]) == 2
    assert "--readme must be the project's README.md" in capsys.readouterr().err
    assert cli(["reproduce", "figure1", "--quick", "--output", str(blocker)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("smembed: error: --output must be a folder; got") and "is a file" in err


def test_unwritable_outputs_are_errors_before_the_run_folder(tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for flag in ("-f", "-tb"):
        code = cli(["train", flag, str(blocker / "sub"), "-f" if flag == "-tb" else "-tb",
                    str(tmp_path / "other"), *QUIET])  # fmt: skip
        assert code == 2
        long = {"-f": "--log-folder", "-tb": "--tensorboard-log"}[flag]
        assert f"{long} must be a folder; got" in capsys.readouterr().err
        assert not (tmp_path / "other").exists()


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("default: [unclosed", "is not valid YAML"),
        ("- a\n- b\n", "must map env ids to entries; got a list"),
        ("default: [1, 2]\n", "must be a mapping of hyperparameters; got a list"),
        ("default:\n  n_timesteps: lots\n", "lspi.yml n_timesteps must be an int >= 1; got 'lots'"),
    ],
)
def test_malformed_hyperparameter_files_are_one_line_errors(tmp_path, monkeypatch, text, fragment):
    from smembed.benchmarks import train
    from smembed.benchmarks.train import preparation

    folder = tmp_path / "hp"
    folder.mkdir()
    (folder / "lspi.yml").write_text(text)
    load = train.load_hyperparams

    def from_folder(algo, env_id, **kw):
        return load(algo, env_id, folder, **kw)

    # resolve reads the files through the name that preparation imported
    monkeypatch.setattr(preparation, "load_hyperparams", from_folder)
    with pytest.raises(ValueError) as info:
        train.resolve(train.TrainConfig())
    assert fragment in str(info.value) and "\n" not in str(info.value).strip()


def test_debug_shows_the_traceback(tmp_path):
    from smembed._checks import ParameterError
    from smembed.benchmarks.cli import UsageError

    with pytest.raises(UsageError) as info:
        cli(["train", "-f", str(tmp_path), "--distance", "foo", "--debug"])
    assert isinstance(info.value.__cause__, ParameterError)


def test_a_run_where_no_checkpoint_is_measured_fails(tmp_path, monkeypatch):
    from smembed.embedding import callback

    def broken(*args, **kwargs):
        raise ValueError("the distance matrix is degenerate")

    monkeypatch.setattr(callback, "evaluate", broken)
    code = cli(["train", "-n", "2000", "-f", str(tmp_path), "-tb", "", *QUIET])
    run = tmp_path / "lspi" / "GridWorld-v0_1"
    status = yaml.safe_load((run / STATUS_FILE).read_text())
    assert code == 1 and status["status"] == "failed"
    assert "no checkpoint could be measured: embedding failed" in status["reason"]


def test_a_crash_saves_no_model_and_records_why(tmp_path):
    from stable_baselines3.common.callbacks import BaseCallback

    from smembed.benchmarks.train import TrainConfig, prepare

    class Crash(BaseCallback):
        def _on_step(self):
            raise RuntimeError("boom")

    run = prepare(TrainConfig(n_timesteps=2000, log_folder=str(tmp_path), tensorboard_log=None,
                              figures=False, verbose=0))  # fmt: skip
    run.callbacks.append(Crash())
    with pytest.raises(RuntimeError, match="boom"):
        run.train()
    assert not run.model_path.exists()
    status = yaml.safe_load((run.run_dir / STATUS_FILE).read_text())
    assert status == {**status, "status": "failed", "reason": "RuntimeError: boom"}


# -- signals: a real process -----------------------------------------------------------------
#: Trains PPO for far longer than the test waits; prints READY once training has started.
SCRIPT = textwrap.dedent(
    """
    import sys
    from stable_baselines3.common.callbacks import BaseCallback
    from smembed.benchmarks import train

    class Ready(BaseCallback):
        def _on_step(self):
            if self.n_calls == 1:
                print("READY", flush=True)
            return True

    run = train.prepare(train.TrainConfig(
        algo="ppo", n_timesteps=10_000_000, log_folder=sys.argv[1], tensorboard_log=None,
        figures=False, verbose=0, n_eval_starts=20, eval_freq=10_000_000,
        hyperparams={"n_steps": 64, "batch_size": 64, "n_epochs": 1}))
    if len(sys.argv) > 2:  # slow saves, so that a second signal lands inside one
        import time
        save = run.model.save
        def slow_save(path, *a, **k):
            print("SAVING", flush=True)
            time.sleep(1.0)
            save(path, *a, **k)
        run.model.save = slow_save
    run.callbacks.append(Ready())
    sys.exit(run.train()["exit_code"])
    """
)


def _start(tmp_path, *extra):
    return subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(tmp_path), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(proc, word):
    deadline = time.monotonic() + 300
    for line in proc.stdout:
        if line.strip() == word:
            return
        assert time.monotonic() < deadline
    raise AssertionError(f"no {word}: {proc.stderr.read()}")


def _finished_run(tmp_path):
    from stable_baselines3 import PPO

    (run,) = (tmp_path / "ppo").iterdir()
    status = yaml.safe_load((run / STATUS_FILE).read_text())
    PPO.load(run / "GridWorld-v0.zip")  # loadable: saved whole
    rows = (run / "embedding.csv").read_text().splitlines()
    assert len(rows) >= 3  # header, checkpoint 0, the final model
    assert not [p for p in run.iterdir() if ".tmp" in p.name]
    return status


@pytest.mark.slow
def test_sigterm_stops_saves_and_exits_143(tmp_path):
    proc = _start(tmp_path)
    _wait_for(proc, "READY")
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=300) == 143
    status = _finished_run(tmp_path)
    assert status["status"] == "interrupted" and status["reason"] == "stopped by SIGTERM"


@pytest.mark.slow
def test_sigint_then_more_during_the_save_exits_130_with_a_loadable_model(tmp_path):
    # Two Ctrl-C 10 ms apart used to leave a zip that PPO.load could not read.
    proc = _start(tmp_path, "slow-save")
    _wait_for(proc, "READY")
    proc.send_signal(signal.SIGINT)
    _wait_for(proc, "SAVING")
    for _ in range(3):
        time.sleep(0.01)
        proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=300) == 130
    assert "already stopping" in proc.stderr.read()
    status = _finished_run(tmp_path)
    assert status["status"] == "interrupted" and status["reason"] == "stopped by SIGINT"


@pytest.mark.slow
def test_two_concurrent_runs_into_one_log_folder_get_two_folders(tmp_path):
    argv = [sys.executable, "-m", "smembed.benchmarks", "train", "-n", "1500", "-f",
            str(tmp_path), "-tb", "", *QUIET]  # fmt: skip
    procs = [subprocess.Popen(argv, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    assert [p.wait(timeout=600) for p in procs] == [0, 0], [p.stderr.read() for p in procs]
    runs = sorted((tmp_path / "lspi").iterdir())
    assert [r.name for r in runs] == ["GridWorld-v0_1", "GridWorld-v0_2"]
    for run in runs:
        assert yaml.safe_load((run / STATUS_FILE).read_text())["status"] == "completed"
        assert len((run / "embedding.csv").read_text().splitlines()) >= 3
        assert (run / "GridWorld-v0.zip").exists()


# -- value parsing: properties ---------------------------------------------------------------
literals = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner, max_size=4)
    ),
    max_leaves=10,
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(literals)
def test_every_python_literal_parses_to_itself(value):
    assert parse_value(repr(value)) == value


@settings(max_examples=150, deadline=None)
@given(st.text(max_size=20))
def test_parse_value_returns_a_value_or_raises_value_error_naming_the_key(text):
    try:
        parse_value(text, key="k")
    except ValueError as e:
        assert str(e).startswith("k: ")


@pytest.mark.slow
def test_ctrl_c_to_the_process_group_loses_no_figure(tmp_path):
    """Ctrl-C reaches every process of the terminal's group: the figures are still all written."""
    import os

    script = SCRIPT.replace("figures=False", "figures=True").replace(
        "eval_freq=10_000_000", "eval_freq=64"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script, str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own group, as a terminal gives it
    )
    _wait_for(proc, "READY")
    time.sleep(3.0)  # a few checkpoints, their figures queued in the worker
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=300) == 130
    (run,) = (tmp_path / "ppo").iterdir()
    steps = [
        int(line.split(",")[1]) for line in (run / "embedding.csv").read_text().splitlines()[1:]
    ]
    drawn = sorted(int(p.stem.split("_")[1]) for p in (run / "figures").glob("embedding_*.png"))
    assert drawn == sorted({*steps[::5], steps[-1]})  # every 5th checkpoint and the last
    names = {p.name for p in (run / "figures").iterdir()}
    assert {"embedding.png", "scree.png", "error_vs_quality.png"} <= names
