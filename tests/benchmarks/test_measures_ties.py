"""``smembed reproduce measures`` and ``ties``, ``--layout``: known answers and the quick runs."""

import csv
import re
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

from smembed import envs  # noqa: F401  (registers GridWorld-v0)
from smembed.benchmarks.cli import main as cli
from smembed.benchmarks.reproduce import measures
from smembed.benchmarks.reproduce._grid import TieBreakPolicy, evaluation_starts, resolve_layout
from smembed.embedding import evaluate, rollout
from smembed.embedding.distances import DISTANCES


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_judge_on_constructed_checkpoints():
    # "good" falls exactly as optimality rises, "flat" is a step (failing: constant).
    rows = []
    for layout in ("a", "b"):
        for k, q in enumerate(np.linspace(0.1, 1.0, 10)):
            rows.append(
                {"layout": layout, "algo": "x", "seed": 0, "checkpoint": k, "optimality": q,
                 "coverage": 1.0 if k == 9 else 0.5, "error:dtw": 0.9 if k < 9 else 0.1,
                 "error:good": 1.0 - q, "aliased:dtw": 0.5, "aliased:good": 0.0}
            )  # fmt: skip
    verdicts = {v["candidate"]: v for v in measures.judge(rows, ["dtw", "good"])}
    assert verdicts["good"]["rho_failing"] == pytest.approx(-1.0)
    assert verdicts["good"]["rho_all"] == pytest.approx(-1.0)
    assert verdicts["good"]["held"] and not verdicts["dtw"]["held"]
    assert verdicts["dtw"]["rho_failing"] is None  # constant where some start fails


def test_score_matches_evaluate_on_the_same_trajectories():
    from tests.embedding.helpers import GreedyPolicy

    env = gym.make("GridWorld-v0", layout="open")
    starts = evaluation_starts(env, 30, 0)  # what the measures experiment measures on
    trajs = rollout(GreedyPolicy(env), env, starts)
    checkpoint = {
        "layout": "open", "rows": resolve_layout("open")[1], "algo": "greedy", "seed": 0,
        "checkpoint": 0, "timesteps": 0, "n_starts": 30,
        "actions": [a[0].astype(np.int8) for a in trajs.actions],
        "reached": trajs.reached[:, 0], "lengths": trajs.lengths[:, 0],
    }  # fmt: skip
    (row,) = measures.score([checkpoint], ["dtw", "erp-cut"])
    for name in ("dtw", "erp-cut"):
        report = evaluate(GreedyPolicy(env), env, starts, distance=name)
        assert row[f"error:{name}"] == pytest.approx(report.procrustes_error, abs=1e-9)
        assert row[f"aliased:{name}"] == pytest.approx(report.aliased_share)
    assert row["optimality"] == 1.0 and row["coverage"] == 1.0


def test_tie_break_policies_are_optimal_and_differ():
    env = gym.make("GridWorld-v0", layout="open")
    rng = np.random.default_rng(0)
    a, b = TieBreakPolicy(env, rng), TieBreakPolicy(env, rng)
    assert not np.array_equal(a.table, b.table)
    for p in (a, b):
        assert evaluate(p, env, graded=None).optimality == 1.0
    # Unique shortest paths: every draw is the same policy.
    corridors = gym.make("GridWorld-v0", layout="corridors")
    free = corridors.unwrapped.distance_to_goal > 0
    tables = [TieBreakPolicy(corridors, rng).table[free] for _ in range(3)]
    assert all(np.array_equal(tables[0], t) for t in tables)


def test_layout_flag(tmp_path, capsys):
    path = tmp_path / "mine.txt"
    path.write_text("G..\n.#.\n...\n")
    assert resolve_layout(str(path)) == ("mine", ("G..", ".#.", "..."))
    bad = tmp_path / "bad.txt"
    bad.write_text("G.\n..x\n")
    cases = [
        (
            ["figure1", "--layout", "nope"],
            r"--layout must be one of \[.*'corridors'.*\] or the path",
        ),
        (["table1", "--layout", "open"], r"--layout applies to the grid experiments"),
        (["figure1", "table1", "--layout", "open"], r"grid experiments .*; got 'table1'\.$"),
        (["figure1", "table1", "--image", "flower.jpg"], r"RovingEye experiments .*got figure1\."),
        (["all", "readme"], r"name: 'all' and 'readme' stand alone; got all readme\."),
        (["ties", "--layout", str(bad)], r"--layout .*bad.txt.*: layout rows must all have"),
    ]
    for argv, match in cases:
        assert cli(["reproduce", *argv, "--output", str(tmp_path / "r")]) == 2
        assert re.search(match, capsys.readouterr().err)
    assert not (tmp_path / "r").exists()  # nothing written before the error


@pytest.mark.slow
def test_measures_and_ties_quick(tmp_path):
    for name in ("measures", "ties"):
        argv = ["reproduce", name, "--quick", "--seeds", "1", "--output", str(tmp_path)]
        assert cli([*argv, "--no-progress"]) == 0
        summary = (tmp_path / name / "summary.md").read_text()
        assert "Criterion: Declared before any result was seen" in summary
    verdicts = _rows(tmp_path / "measures" / "measures.csv")
    assert [v["candidate"] for v in verdicts] == list(DISTANCES)  # every candidate, failed too
    assert {v["held"] for v in verdicts} <= {"True", "False"}
    assert len(list((tmp_path / "measures" / "cache").glob("*.pkl"))) == len(measures.ALGOS)
    ties = _rows(tmp_path / "ties" / "ties.csv")
    assert {r["optimality"] for r in ties} == {"1.0"}


def test_figure1_takes_its_tie_break_range_from_the_ties_experiment(tmp_path):
    """One source: the rows Figure 1 cites are those ``reproduce ties`` writes for its layout."""
    from smembed.benchmarks.reproduce import ReproduceConfig, run_experiment
    from smembed.benchmarks.reproduce._grid import ties_experiment

    config = ReproduceConfig(seeds=2, progress=False, layout="open", output=tmp_path)
    run_experiment("ties", config)
    written = _rows(tmp_path / "ties--open" / "ties.csv")
    assert len(written) == 2 * 4  # four policies per seed
    cited = ties_experiment(resolve_layout("open")[1], seeds=2, quick=False)
    assert [(int(r["seed"]), int(r["policy"])) for r in written] == [
        (r["seed"], r["policy"]) for r in cited
    ]
    for key in ("procrustes_error", "graded_error"):
        assert [float(r[key]) for r in written] == pytest.approx([r[key] for r in cited])
    assert len({r["procrustes_error"] for r in cited}) > 1  # the policies differ


@pytest.mark.slow
def test_measures_trainings_in_two_processes_give_the_same_checkpoints(tmp_path):
    """--jobs 2 trains the missing runs in spawned processes; the checkpoints do not change."""
    from smembed.benchmarks.reproduce import ReproduceConfig

    config = ReproduceConfig(seeds=1, quick=True, progress=False, layout="open")
    serial = measures.collect(config, tmp_path / "serial")
    pooled = measures.collect(replace(config, jobs=2), tmp_path / "pooled")
    assert len(pooled) == len(serial) > len(measures.ALGOS)
    for a, b in zip(serial, pooled, strict=True):
        same = ("algo", "checkpoint", "timesteps")
        assert [a[k] for k in same] == [b[k] for k in same]
        np.testing.assert_array_equal(a["reached"], b["reached"])
        assert all(np.array_equal(x, y) for x, y in zip(a["actions"], b["actions"], strict=True))
    with pytest.raises(ValueError, match="--jobs must be an int >= 1; got 0"):
        ReproduceConfig(jobs=0)
