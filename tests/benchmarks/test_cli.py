import re
import subprocess
import sys

import pytest

from smembed.benchmarks.bench import env as bench_env
from smembed.benchmarks.cli import main


def test_help_lists_subcommands(capsys):
    try:
        main(["--help"])
    except SystemExit as e:
        assert e.code == 0
    out = capsys.readouterr().out
    assert "bench" in out and "demo" in out


def test_bench_env_prints_ratio(capsys, monkeypatch):
    monkeypatch.setattr(bench_env, "CASES", bench_env.CASES[:1])
    assert main(["bench", "env", "--steps", "500", "--repeats", "1", "--no-goals"]) == 0
    out = capsys.readouterr().out
    assert "FrozenLake-v1 (peer)" in out and "GridWorld-v0 open" in out
    ratio = float(out.strip().splitlines()[-1].split("|")[3])
    assert ratio > 0


def test_demo_writes_png(tmp_path):
    out = tmp_path / "g.png"
    code = subprocess.run(
        [sys.executable, "-m", "benchmarks", "demo", "--layout", "open", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert code.returncode == 0, code.stderr
    assert out.stat().st_size > 100 and "random rollout" in code.stdout


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["bench", "env", "--steps", "0"], r"--steps and --repeats must be >= 1; got 0"),
        (["bench", "mds", "--repeats", "0"], r"--repeats and --k must be >= 1"),
        (["bench", "dtw", "--n", "1"], r"every n >= 2"),
        (["bench", "lspi", "--sizes", "1"], r"sizes must be ints >= 2; got \[1\]"),
        (["bench", "scale", "--eye-n", "3"], r"eye_n and accuracy_n must be >= 10"),
        (["bench", "cold", "--repeats", "0"], r"repeats must be >= 1; got 0"),
    ],
    ids=["env", "mds", "dtw", "lspi", "scale", "cold"],
)
def test_bad_bench_flags_exit_2_with_one_line_and_print_nothing(argv, match, capsys):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("smembed: error: ") and captured.err.count("\n") == 1
    assert re.search(match, captured.err), captured.err
