"""The suite's tables under faults (issue 20): damaged tables found and repaired, signals.

One complete tiny run (real Ray, in this process) is made once for the module; each damage
case works on a copy of it. The signal cases run ``smembed suite run`` as a subprocess and
send it a real signal.
"""

import csv
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from smembed.benchmarks.cli import main
from smembed.benchmarks.suite.definition import load_suite
from smembed.benchmarks.suite.runner import (
    RESULTS,
    TRIALS,
    RunConfig,
    check_tables,
    read_trials,
    run_suite,
)

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.slow

TINY = Path(__file__).with_name("tiny.yml")
#: one experiment, LSPI and the two references, two seeds: 6 trials
SELECT = {"experiments": ["grid/l-room"], "algorithms": ["lspi"], "seeds": 2}
LSPI, RANDOM, ORACLE = "grid/l-room|lspi|0", "grid/l-room|random|1", "grid/l-room|oracle|0"
#: columns that differ between two runs of the same trial (ids, clocks)
VOLATILE = {"attempt", "eval_time"}


@pytest.fixture(scope="module")
def complete(tmp_path_factory):
    """A finished run folder (and Ray, up for the module's resumes)."""
    ray.init(
        num_cpus=2, object_store_memory=80 * 2**20, include_dashboard=False, log_to_driver=False
    )
    out = tmp_path_factory.mktemp("complete") / "run"
    run_suite(RunConfig(suite=load_suite(TINY), output=out, progress=False, **SELECT))
    yield out
    ray.shutdown()


def rows_of(folder):
    with open(folder / RESULTS, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def measured(rows):
    """What a trial measured, without ids and clocks: comparable across reruns."""
    return sorted(
        tuple(sorted((k, v) for k, v in r.items() if k not in VOLATILE and v != "")) for r in rows
    )


def lines(path):
    return path.read_bytes().splitlines(keepends=True)


def line_of(path, trial, nth=0):
    """Index of the ``nth`` line of ``path`` that holds a row of ``trial``."""
    hits = [i for i, line in enumerate(lines(path)) if line.startswith(trial.encode() + b",")]
    return hits[nth]


# -- the damage cases: (name, damage(folder) -> trials that must run again, fragment) -------------
def cut_to_two_thirds(folder):
    data = (folder / RESULTS).read_bytes()
    cut = len(data) * 2 // 3
    (folder / RESULTS).write_bytes(data[:cut])
    ends = 0
    cut_off = set()
    for line in lines(folder.parent / "complete-copy" / RESULTS):
        ends += len(line)
        if ends > cut:
            cut_off.add(line.split(b",")[0].decode())
    return cut_off


def non_utf8_results(folder):
    ls = lines(folder / RESULTS)
    i = line_of(folder / RESULTS, RANDOM)
    ls[i] = ls[i].replace(b",", b",\xff\xfe", 1)
    (folder / RESULTS).write_bytes(b"".join(ls))
    return {RANDOM}


def non_utf8_trials(folder):
    ls = lines(folder / TRIALS)
    i = line_of(folder / TRIALS, ORACLE)
    ls[i] = ls[i][:10] + b"\x80\x81\x82" + ls[i][13:]
    (folder / TRIALS).write_bytes(b"".join(ls))
    return {ORACLE}


def missing_row(folder):
    ls = lines(folder / RESULTS)
    del ls[line_of(folder / RESULTS, LSPI, 1)]
    (folder / RESULTS).write_bytes(b"".join(ls))
    return {LSPI}


def extra_row(folder):
    ls = lines(folder / RESULTS)
    ls.append(ls[line_of(folder / RESULTS, RANDOM)])
    (folder / RESULTS).write_bytes(b"".join(ls))
    return {RANDOM}


def duplicated_row(folder):
    # same count, but one checkpoint twice and another gone
    ls = lines(folder / RESULTS)
    ls[line_of(folder / RESULTS, LSPI, 1)] = ls[line_of(folder / RESULTS, LSPI, 0)]
    (folder / RESULTS).write_bytes(b"".join(ls))
    return {LSPI}


def changed_value(folder):
    rows = rows_of(folder)
    row = next(r for r in rows if r["trial"] == LSPI and r["checkpoint"] == "1")
    row["procrustes_error"] = str(float(row["procrustes_error"]) + 0.01)
    with open(folder / RESULTS, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return {LSPI}


DAMAGE = [
    ("cut to 2/3", cut_to_two_thirds, "results.csv line "),
    ("non-UTF-8 results row", non_utf8_results, f"(trial {RANDOM}): not UTF-8"),
    ("non-UTF-8 trials row", non_utf8_trials, "trials.csv line "),
    ("missing row", missing_row, f"trial {LSPI} has"),
    ("extra row", extra_row, f"trial {RANDOM} has 2 rows; trials.csv records 1"),
    ("duplicated row", duplicated_row, "more than once"),
    ("changed value", changed_value, "differ from the checksum"),
]


@pytest.mark.parametrize(("name", "damage", "fragment"), DAMAGE, ids=[d[0] for d in DAMAGE])
def test_damaged_tables_are_refused_by_report_and_repaired_by_resume(
    complete, tmp_path, capsys, name, damage, fragment
):
    assert check_tables(complete)[0].ok  # the complete run is intact
    folder = tmp_path / "run"
    shutil.copytree(complete, folder)
    shutil.copytree(complete, tmp_path / "complete-copy")
    rerun = damage(folder)
    assert rerun
    damaged = {n: (folder / n).read_bytes() for n in (RESULTS, TRIALS)}
    before = read_trials(complete)

    # report: exit 2, one line naming the file (and the trial), nothing written
    assert main(["suite", "report", str(folder)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("smembed: error: suite report: ") and err.count("\n") == 1, err
    assert fragment in err and "Traceback" not in err, err
    assert not (folder / "leaderboard.md").exists()

    # resume: exactly the damaged trials run again; the damaged tables are kept aside
    config = RunConfig(suite=load_suite(TINY), output=folder, resume=True, progress=False, **SELECT)
    result = run_suite(config)
    assert set(result["ran"]) == rerun, result["ran"]
    assert "resume: " in capsys.readouterr().err
    kept = {p.name.split(".damaged-")[0]: p.read_bytes() for p in folder.glob("*.damaged-*")}
    assert kept == damaged
    verdict, _, _ = check_tables(folder)
    assert verdict.ok, verdict.problems
    # nothing a complete trial wrote is lost; the rerun measured the same again
    old, new = rows_of(complete), rows_of(folder)
    for tid in before:
        of_old = [r for r in old if r["trial"] == tid]
        of_new = [r for r in new if r["trial"] == tid]
        if tid in rerun:
            assert measured(of_new) == measured(of_old), tid
        else:
            assert of_new == of_old, tid
    assert main(["suite", "report", str(folder), "--reps", "50"]) == 0


def test_a_folder_made_before_checksums_is_checked_by_row_count(complete, tmp_path):
    """Folders made before the checksum column (results/suite/) are checked by count only."""
    folder = tmp_path / "run"
    shutil.copytree(complete, folder)
    trials = list(csv.DictReader(open(folder / TRIALS, newline="")))
    with open(folder / TRIALS, "w", newline="") as f:
        writer = csv.DictWriter(f, [c for c in trials[0] if c != "checksum"], extrasaction="ignore")
        writer.writeheader()
        writer.writerows(trials)
    assert check_tables(folder)[0].ok
    missing_row(folder)
    assert list(check_tables(folder)[0].damaged) == [LSPI]


# -- signals -------------------------------------------------------------------------------------
def _driver(out):
    cmd = [sys.executable, "-m", "smembed.benchmarks", "suite", "run", "--suite", str(TINY),
           "--experiments", "grid/l-room", "--algos", "lspi", "--seeds", "2",
           "--max-concurrent", "1", "-o", str(out), "--no-report"]  # fmt: skip
    return subprocess.Popen(
        cmd, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


@pytest.mark.parametrize(
    ("signum", "to_group"),
    [(signal.SIGINT, True), (signal.SIGTERM, False)],
    ids=["SIGINT to the process group (Ctrl-C)", "SIGTERM to the driver (kill, timeout)"],
)
def test_a_signal_stops_the_suite_cleanly_and_resume_finishes_it(
    complete, tmp_path, signum, to_group
):
    out = tmp_path / "run"
    proc = _driver(out)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and not read_trials(out):
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.1)
        (os.killpg if to_group else os.kill)(proc.pid, signum)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 128 + signum, err
    assert "Traceback" not in err and "SIGTERM received" not in err, err
    resume = [line for line in err.splitlines() if line.startswith("resume with: ")]
    assert len(resume) == 1 and resume[0].endswith(f"-o {out} --resume"), err
    assert f"stopped by {signal.Signals(signum).name}" in err
    before = read_trials(out)
    assert 1 <= len(before) < 6
    verdict, _, _ = check_tables(out)
    assert verdict.ok, verdict.problems  # no row of a dropped trial was left behind
    # the printed command finishes the run (here in-process, on the module's Ray)
    argv = shlex.split(resume[0].removeprefix("resume with: smembed "))
    assert main([*argv, "--no-progress", "--no-report"]) == 0
    after = read_trials(out)
    assert len(after) == 6 and {t["status"] for t in after.values()} == {"done"}
    assert {k: after[k] for k in before} == before
    assert check_tables(out)[0].ok
    keys = Counter((r["experiment"], r["algo"], r["seed"], r["timesteps"]) for r in rows_of(out))
    assert max(keys.values()) == 1


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_the_report_of_a_finished_run_ends_it_with_one_line(
    complete, tmp_path, signum, monkeypatch, capsys
):
    """A real signal to this process while the report is written: exit 128 + signum, no
    traceback, the tables as they were, and the command that writes the report again."""
    from smembed.benchmarks.suite import report
    from smembed.benchmarks.suite.cli import report_after_run

    folder = tmp_path / "run"
    shutil.copytree(complete, folder)
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.suffix == ".csv"}
    handlers = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)

    def interrupted(folder, reps):
        os.kill(os.getpid(), signum)
        time.sleep(5)  # the handler raises before this ends
        raise AssertionError("the signal did not stop the report")

    monkeypatch.setattr(report, "write_report", interrupted)
    assert report_after_run(folder) == 128 + signum
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"stopped by {signal.Signals(signum).name}" in err, err
    assert err.rstrip().endswith(f"smembed suite report {folder}"), err
    assert {p.name: p.read_bytes() for p in folder.iterdir() if p.suffix == ".csv"} == before
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == handlers
    monkeypatch.undo()
    assert report_after_run(folder, reps=50) is None  # and it can then be written
    assert (folder / "leaderboard.md").exists()
