"""`smembed reproduce beyond-maze` and `smembed bench maze` (the maze extra, which CI installs)."""

import csv

import numpy as np
import pytest

from smembed.benchmarks.cli import main as cli
from smembed.benchmarks.reproduce.beyond_maze import ALGOS, REFERENCES, verdicts


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_beyond_maze_quick(tmp_path):
    argv = ["reproduce", "beyond-maze", "--quick", "--seeds", "1", "--output", str(tmp_path)]
    assert cli([*argv, "--no-progress"]) == 0
    out = tmp_path / "beyond-maze"
    rows = _rows(out / "beyond-maze.csv")
    assert [r["policy"] for r in rows] == [*REFERENCES, *ALGOS]
    oracle, walk = rows[0], rows[1]
    assert float(oracle["success_rate"]) == 1.0 > float(walk["success_rate"])
    assert float(oracle["procrustes_error"]) < float(walk["procrustes_error"])
    steps = {r["policy"]: int(r["timesteps"]) for r in _rows(out / "beyond-maze_checkpoints.csv")}
    assert set(steps) == set(ALGOS) and min(steps.values()) >= 300  # every learner trained
    speed = _rows(out / "beyond-maze_speed.csv")
    assert [r["rollout"] for r in speed] == ["random walk", "waypoint oracle"]
    assert all(float(r["gap"]) > 0 for r in speed)
    summary = (out / "summary.md").read_text()
    assert "Recovers the maze" in summary and "Follows the walls" in summary
    assert (out / "beyond-maze.png").stat().st_size > 10_000


def _row(policy, seed, error, graded, geodesic):
    return {
        "policy": policy, "seed": seed, "procrustes_error": error, "graded_error": graded,
        "error_vs_geodesic": geodesic,
    }  # fmt: skip


def test_the_declared_verdicts_follow_the_rules_and_can_fail():
    good = [
        _row("oracle", 0, 0.2, 0.2, 0.1), _row("random walk", 0, 0.9, 0.9, 0.9),
        _row("oracle", 1, 0.3, 0.5, 0.2), _row("random walk", 1, 0.8, 0.9, 0.8),
    ]  # fmt: skip
    # paper's: 1 - 0.25 / 0.85 = 0.71; graded: 1 - 0.35 / 0.9 = 0.61; geodesic below in both
    assert verdicts(good) == {
        "recovers (procrustes_error)": True,
        "recovers (graded_error)": True,
        "follows the walls": True,
    }
    # Scale below 0.5 on the mean: not recovered, even though below the walk in every seed.
    weak = [_row("oracle", 0, 0.6, 0.6, 0.7), _row("random walk", 0, 0.9, 0.9, 0.9)]
    assert not verdicts(weak)["recovers (procrustes_error)"]
    assert not verdicts(weak)["follows the walls"]  # farther from the geodesic layout
    # One seed above the walk: not recovered, whatever the mean.
    split = [
        _row("oracle", 0, 0.1, 0.1, 0.1), _row("random walk", 0, 0.9, 0.9, 0.9),
        _row("oracle", 1, 0.8, 0.8, 0.1), _row("random walk", 1, 0.7, 0.7, 0.7),
    ]  # fmt: skip
    assert not verdicts(split)["recovers (procrustes_error)"]


def test_bench_maze_prints_both_rates_and_the_verdict(capsys):
    assert cli(["bench", "maze", "--starts", "4", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    rows = [line.split("|") for line in out.splitlines() if line.startswith("| rollout, ")]
    assert [r[1].strip() for r in rows] == ["rollout, random walk", "rollout, waypoint oracle"]
    gaps = [float(r[5]) for r in rows]
    assert all(np.isfinite(gaps)) and min(gaps) > 0
    assert f"largest gap {max(gaps):.2f}x; target < 1.5x: " in out
    assert cli(["bench", "maze", "--starts", "2"]) == 2  # a usage error, before any timing
