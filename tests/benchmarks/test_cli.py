import subprocess
import sys

from smembed.benchmarks import bench_env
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
