"""The geometry suite through real Ray on this machine (one Ray per module: ray.init is slow)."""

import csv
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from smembed.benchmarks.suite.definition import load_suite
from smembed.benchmarks.suite.report import write_report
from smembed.benchmarks.suite.runner import (
    RESULTS,
    RunConfig,
    check_tables,
    read_trials,
    run_suite,
)
from smembed.benchmarks.suite.trial import row_key

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[3]
TINY = Path(__file__).with_name("tiny.yml")
TINY_V1 = Path(__file__).with_name("tiny-v1.yml")


@pytest.fixture(scope="module")
def local_ray(tmp_path_factory):
    # workers inherit the environment: they import the failing algorithm from the repository
    # and count its attempts in a file
    attempts = tmp_path_factory.mktemp("attempts") / "attempts.txt"
    saved = {k: os.environ.get(k) for k in ("PYTHONPATH", "SMEMBED_TEST_ATTEMPTS")}
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), saved["PYTHONPATH"]) if p)
    os.environ["SMEMBED_TEST_ATTEMPTS"] = str(attempts)
    ray.init(
        num_cpus=2, object_store_memory=80 * 2**20, include_dashboard=False, log_to_driver=False
    )
    yield attempts
    ray.shutdown()
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def rows_of(folder):
    with open(folder / RESULTS, newline="") as f:
        return list(csv.DictReader(f))


def check_complete(folder, trials):
    rows = rows_of(folder)
    keys = Counter(row_key(r) for r in rows)
    assert max(keys.values()) == 1, "a checkpoint row is duplicated"
    per_trial = Counter(r["trial"] for r in rows)
    for tid, t in trials.items():
        if t["status"] == "done":
            assert per_trial[tid] == int(t["n_rows"]) >= 1, tid
    assert set(per_trial) <= {k for k, t in trials.items() if t["status"] == "done"}
    return rows


def test_tiny_suite_table_report_and_leaderboard(local_ray, tmp_path):
    out, mirror = tmp_path / "run", tmp_path / "storage" / "run"
    config = RunConfig(suite=load_suite(TINY), output=out, progress=False, storage=str(mirror))
    result = run_suite(config)
    trials = read_trials(out)
    # 2 experiments x (2 learners + 2 references) x 2 seeds
    assert len(trials) == 16 and len(result["ran"]) == 16
    # --storage: a copy of the folder after every trial (here a local path; any pyarrow URI)
    for name in ("results.csv", "trials.csv", "run.json"):
        assert (mirror / name).read_bytes() == (out / name).read_bytes()
    assert {t["status"] for t in trials.values()} == {"done"}
    rows = check_complete(out, trials)
    # every trial records its rows' checksum and the Ray node it ran on; the tables verify
    assert all(len(t["checksum"]) == 16 and t["node"] for t in trials.values())
    assert check_tables(out)[0].ok
    learner_rows = [r for r in rows if r["algo"] == "lspi"]
    assert all(r["procrustes_error"] != "" for r in rows)
    # a learner has several checkpoints; a reference one
    assert len({r["checkpoint"] for r in learner_rows}) > 2
    assert {r["checkpoint"] for r in rows if r["algo"] == "random"} == {"0"}
    paths = write_report(out, reps=200)
    assert {p.name for p in paths} >= {"leaderboard.md", "summary.md", "iqm.png", "heatmap.png"}
    board = (out / "leaderboard.md").read_text().splitlines()
    body = [line for line in board[2:] if line.startswith("| ")]
    names = [line.split("|")[1].strip() for line in body]
    assert names[:2] in (["lspi", "a2c"], ["a2c", "lspi"])
    header = [c.strip() for c in board[0].strip("|").split("|")]
    experiments = header.index("experiments")
    assert all(line.split("|")[1 + experiments].strip() == "2" for line in body)
    assert any(n.startswith("random (reference") for n in names)
    # the references are 0 and 1 by construction on their own mean
    with open(out / "scores.csv", newline="") as f:
        scores = list(csv.DictReader(f))
    assert len(scores) == 16
    oracle = [float(s["geometry_score"]) for s in scores if s["algo"] == "oracle"]
    assert all(abs(v - 1) < 1e-9 for v in oracle)  # deterministic oracle: identical errors


def test_failing_algorithm_is_retried_then_marked_failed(local_ray, tmp_path):
    out = tmp_path / "run"
    config = RunConfig(
        suite=load_suite(TINY),
        output=out,
        experiments=["grid/l-room"],
        algorithms=["lspi", "tests.benchmarks.suite.failing:Exploding"],
        seeds=1,
        retries=1,
        progress=False,
    )
    result = run_suite(config)
    trials = read_trials(out)
    bad = trials["grid/l-room|tests.benchmarks.suite.failing:Exploding|0"]
    assert bad["status"] == "failed" and "boom" in bad["error"]
    assert result["failed"] == [bad["trial"]]
    others = [t for k, t in trials.items() if k != bad["trial"]]
    assert len(others) == 3 and all(t["status"] == "done" for t in others)
    rows = check_complete(out, trials)
    assert bad["trial"] not in {r["trial"] for r in rows}
    assert local_ray.read_text().count("attempt") == 2  # Ray ran it again once (retries=1)


def test_resume_after_killing_the_driver_runs_only_the_missing_trials(local_ray, tmp_path):
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "smembed.benchmarks",
        "suite",
        "run",
        "--suite",
        str(TINY),
        "--experiments",
        "grid/l-room",
        "--max-concurrent",
        "1",
        "-o",
        str(out),
        "--no-report",
        "--no-progress",
    ]
    proc = subprocess.Popen(
        cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and len(read_trials(out)) < 3:
            assert proc.poll() is None, "the driver ended before it was killed"
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and the Ray it started
        proc.wait()
    before = read_trials(out)
    assert 3 <= len(before) < 8
    kept = {(r["trial"], r["checkpoint"]): r for r in rows_of(out) if r["trial"] in before}
    result = run_suite(
        RunConfig(
            suite=load_suite(TINY),
            output=out,
            experiments=["grid/l-room"],
            resume=True,
            progress=False,
        )
    )
    after = read_trials(out)
    assert len(after) == 8 and {t["status"] for t in after.values()} == {"done"}
    assert sorted(result["ran"]) == sorted(set(after) - set(before))
    rows = check_complete(out, after)
    # the rows of the trials finished before the kill are still there, unchanged
    now = {(r["trial"], r["checkpoint"]): r for r in rows}
    assert all(now[k] == v for k, v in kept.items())
    # one row per checkpoint, and the tables agree with each other (counts, checksums)
    keys = Counter(
        (r["experiment"], r["algo"], r["seed"], r["timesteps"], r.get("draw", "")) for r in rows
    )
    assert max(keys.values()) == 1
    assert check_tables(out)[0].ok


def test_bench_suite_measures_both_passes(local_ray):
    import argparse

    from smembed.benchmarks.bench import suite as bench_suite

    args = argparse.Namespace(suite=str(TINY), experiments=["grid/l-room"], algos=["lspi"],
                              seeds=1, scale=0.5)  # fmt: skip
    r = bench_suite.main(args)
    assert r["trials"] == 3  # lspi and the two references
    assert r["wall_1"] > 0 and r["wall_2"] > 0
    assert r["speedup"] == pytest.approx(r["wall_1"] / r["wall_2"])
    assert 0 <= r["overhead_share"] < 1
    text = bench_suite.format_result(r, args)
    assert f"{r['speedup']:.2f}x (target >= 1.6x)" in text and "% of a trial's time" in text


def test_v1_suite_on_a_made_up_world_runs_with_its_band(local_ray, tmp_path):
    out = tmp_path / "run"
    suite = load_suite(TINY_V1)
    run_suite(RunConfig(suite=suite, output=out, progress=False))
    trials = read_trials(out)
    # 1 experiment x (3 references + 2 learners) x 5 seeds
    assert len(trials) == 25 and {t["status"] for t in trials.values()} == {"done"}
    rows = check_complete(out, trials)
    band = [r for r in rows if r["algo"] == "optimal"]
    assert len(band) == 5 * suite.band
    assert {r["draw"] for r in band} == {"0", "1", "2"} and {r["checkpoint"] for r in band} == {"0"}
    assert all(r["draw"] == "" for r in rows if r["algo"] != "optimal")
    assert all(float(r["optimality"]) == 1.0 for r in band)
    budgets = {r["algo"]: r["budget"] for r in rows}
    assert budgets["a2c"] == "300" and budgets["lspi"] == "600"  # a2c's own key wins
    # and it reports the v1 way: every learner listed, the band as a reference row
    paths = {p.name for p in write_report(out, reps=100)}
    assert {"leaderboard.md", "summary.md", "steps.png", "example.md"} <= paths
    board = (out / "leaderboard.md").read_text()
    names = [ln.split("|")[1].strip() for ln in board.splitlines()[2:] if ln.startswith("| ")]
    assert any(n.startswith("lspi") for n in names) and any(n.startswith("a2c") for n in names)
    assert any(n.startswith("optimal-policy band") for n in names)
    with open(out / "scores.csv", newline="") as f:
        scores = list(csv.DictReader(f))
    assert len(scores) == 5 * (2 + suite.band + 2)  # one per run; the band: one per draw
    for s in scores:  # a run has a geometry score exactly when it became competent
        learner = s["algo"] in ("lspi", "a2c")
        if learner:
            scored = s["geometry_score"] not in ("", "nan")
            assert scored == (s["competent"] == "True"), s


TINY_V3 = Path(__file__).with_name("tiny-v3.yml")


def test_a_levels_suite_runs_quick_and_reports_the_levels_way(local_ray, tmp_path):
    """`smembed suite run --suite tiny-v3.yml --quick`, then its report (geometry-v3)."""
    from smembed.benchmarks.cli import main as cli

    out = tmp_path / "run"
    argv = ["suite", "run", "--suite", str(TINY_V3), "--quick", "-o", str(out), "--no-progress"]
    assert cli(argv) == 0
    trials = read_trials(out)
    # grid/zigzag x (2 learners + random + oracle + band) x 2 seeds
    assert len(trials) == 10 and {t["status"] for t in trials.values()} == {"done"}
    rows = check_complete(out, trials)
    learner = [r for r in rows if r["algo"] in ("lspi", "a2c")]
    assert {r["embedded"] for r in learner} <= {"0", "1"} and any(
        r["embedded"] == "1" for r in learner
    )
    # the run's own report (written after it) is the levels report
    names = {p.name for p in out.iterdir()}
    assert {"pairs.csv", "reread.csv", "diagnostics.md", "poi.png", "curves.png"} <= names
    with open(out / "scores.csv", newline="") as f:
        scores = list(csv.DictReader(f))
    # per seed: 2 learners, random, oracle (a grid's starts are every cell: no fresh draw), band
    assert len(scores) == 2 * (2 + 1 + 1 + load_suite(TINY_V3).band)
    reads = [s for s in scores if s["algo"] in ("lspi", "a2c")]
    for s in reads:  # a read at a level exactly when the run reached it, within its bracket
        for level in ("below", "competence", "full"):
            if s[f"reached_{level}"] == "True":
                assert s[f"score_graded_error_{level}"] not in ("", "nan")
                assert (
                    float(s[f"q_hi_{level}"])
                    >= {"below": 0.5, "competence": 0.9, "full": 1.0}[level]
                )
            else:
                assert s[f"score_graded_error_{level}"] in ("", "nan")
    summary = (out / "summary.md").read_text()
    assert summary.startswith("### The geometry suite (tiny-levels-v3): at matched quality")
    assert "*Rule:*" in summary and "*Margin:*" in summary and "Command:" in summary
    # and the report again, from the command, gives the same files
    before = (out / "leaderboard.md").read_text()
    assert cli(["suite", "report", str(out), "--reps", "2000"]) == 0
    assert (out / "leaderboard.md").read_text() == before
