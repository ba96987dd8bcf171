import subprocess
import sys

import cv2

from smembed.benchmarks.bench import env as bench_env
from smembed.benchmarks.cli import main


def test_bench_env_times_roving_eye_steps_and_goals(capsys, monkeypatch):
    rows = [c for c in bench_env.CASES if c[1].startswith("RovingEye")]
    assert {c[2].get("action_type", "discrete16") for c in rows} == {"discrete16", "continuous"}
    monkeypatch.setattr(bench_env, "CASES", rows[:2])
    assert main(["bench", "env", "--steps", "300", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    for label, _, _ in rows[:2]:
        line = next(x for x in out.splitlines() if x.startswith(f"| {label} "))
        assert float(line.split("|")[3]) > 0
    assert "filters + ascent + goals + regions" in out
    total = next(x for x in out.splitlines() if x.startswith("goals + regions"))
    assert float(total.split(":")[1].split()[0]) > 0


def test_demo_draws_roving_eye(tmp_path):
    out = tmp_path / "eye.png"
    cmd = [sys.executable, "-m", "benchmarks", "demo", "--env", "RovingEye-v0", "--starts", "2"]
    done = subprocess.run([*cmd, "-o", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "largest region" in done.stdout and done.stdout.count("reached the goal") == 4
    frame = cv2.imread(str(out))
    assert frame.shape == (428, 640, 3)
