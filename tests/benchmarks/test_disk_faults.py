"""A full disk and a read-only folder, for ``train``, ``suite run`` and ``suite report`` (issue 31).

The disk is a real tmpfs of its own (``mount -t tmpfs``, as root), filled to the free space a
case wants; where it cannot be mounted, those cases are skipped and the simulated ones below
(an ``ENOSPC`` raised by the write itself) still run. What every case holds: one line naming a
file, a non-zero exit, no traceback, nothing half written that a later command would read as
data (no 0-byte table, no temporary file, no cut row), the status record saying what happened,
and the closing lines naming only files that exist.
"""

import errno
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from smembed.benchmarks.cli import main

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "benchmarks" / "suite" / "tiny.yml"
PAGE = 4096


class Disk:
    """A mounted tmpfs; :meth:`leave` fills it to a free space, :meth:`free` empties the filler."""

    def __init__(self, path):
        self.path = path
        self.filler = path / ".filler"

    def available(self):
        return os.statvfs(self.path).f_bavail * os.statvfs(self.path).f_frsize

    def leave(self, free):
        self.free_up()
        with open(self.filler, "wb") as f:
            f.write(b"\0" * max(0, self.available() - free))
        assert abs(self.available() - free) <= PAGE, self.available()

    def free_up(self):
        self.filler.unlink(missing_ok=True)

    def read_only(self):
        subprocess.run(["mount", "-o", "remount,ro", str(self.path)], check=True)


@pytest.fixture
def disk(tmp_path):
    path = tmp_path / "disk"
    path.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(path)], capture_output=True
    )
    if done.returncode != 0:
        pytest.skip(f"no tmpfs can be mounted here ({done.stderr.decode().strip()})")
    try:
        yield Disk(path)
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def _smembed(*argv, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "smembed.benchmarks", *argv],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=900,
    )  # fmt: skip


def _no_half_files(folder):
    """No 0-byte file, no temporary file, no table cut in the middle of a row."""
    for p in folder.rglob("*"):
        if p.is_file() and p.name != ".filler":
            assert ".tmp" not in p.name, p
            assert p.stat().st_size > 0, f"{p} is empty"
            if p.suffix == ".csv":
                assert p.read_bytes().endswith(b"\n"), f"{p} ends in half a row"


def _error_line(done):
    assert "Traceback" not in done.stderr, done.stderr[-3000:]
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("smembed: error: cannot write "), done.stderr[-3000:]
    assert "No space left on device" in last or "Read-only file system" in last, last
    return last


# -- train --------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("free_kb", [8, 36, 100, 300])
def test_train_on_a_full_disk_names_the_file_and_records_the_failure(disk, tmp_path, free_kb):
    disk.leave(free_kb * 1024)
    logs = disk.path / "logs"
    done = _smembed("train", "-n", "3000", "-f", str(logs), "-tb", "", cwd=tmp_path)
    runs = list(logs.glob("lspi/GridWorld-v0_*")) if logs.exists() else []
    disk.free_up()
    if logs.exists():
        _no_half_files(logs)
    status = {}
    if runs and (runs[0] / "status.yml").exists():
        status = yaml.safe_load((runs[0] / "status.yml").read_text())
    if done.returncode == 0:  # it fitted: everything it names exists
        assert status["status"] == "completed", done.stdout
        for line in done.stdout.splitlines():
            if line.startswith(("model:", "checkpoints:", "figures:")):
                path = Path(line.split(":", 1)[1].split(" (")[0].strip())
                assert path.exists() and (path.is_dir() or path.stat().st_size), line
        return
    assert done.returncode == 1, done.stderr[-3000:]
    last = _error_line(done)
    assert str(logs) in last, last  # the file that could not be written
    assert status.get("status") != "running", (status, last)  # never a stale "running"
    if status:
        assert status["status"] == "failed" and "cannot write" in status["reason"], status


# -- the suite ----------------------------------------------------------------------------------
def _synthetic_run(folder):
    from tests.benchmarks.suite.test_leaderboard import synthetic, write_folder

    rows, trials = synthetic()
    return write_folder(folder, rows, trials)


def _last_line(err):
    """The one error line; besides it only the note on a folder from before fingerprints."""
    lines = err.splitlines()
    assert lines and all(ln.startswith("report: ") for ln in lines[:-1]), err
    assert "Traceback" not in err
    return lines[-1]


def _tree(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def test_report_on_a_full_disk_leaves_the_previous_report_whole(disk, tmp_path, capsys):
    folder = _synthetic_run(disk.path / "run")
    assert main(["suite", "report", str(folder), "--reps", "50"]) == 0
    capsys.readouterr()  # the note that a folder from before fingerprints is taken as it is
    before = _tree(folder)
    for free in (0, 8 * 1024, 64 * 1024):
        disk.leave(free)
        assert main(["suite", "report", str(folder), "--reps", "50"]) == 1
        err = _last_line(capsys.readouterr().err)
        assert err.startswith("smembed: error: cannot write "), err
        assert "the report was not written (its previous files are as they were)" in err
        assert _tree(folder) == before  # no 0-byte scores.csv, no half figure, nothing new
        assert not (folder / ".previous").exists() and not (folder / ".lock").exists()
    disk.free_up()
    assert main(["suite", "report", str(folder), "--reps", "50"]) == 0


def test_read_only_output_is_one_line_for_run_report_and_train(disk, tmp_path, capsys):
    folder = _synthetic_run(disk.path / "run")
    before = _tree(folder)
    disk.read_only()
    assert main(["suite", "report", str(folder), "--reps", "50"]) == 1
    err = _last_line(capsys.readouterr().err)
    assert "Read-only file system (EROFS)" in err, err
    assert _tree(folder) == before
    out = disk.path / "new-run"
    assert main(["suite", "run", "--suite", str(TINY), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert "-o must be a folder that can be written" in err and "Read-only" in err, err
    assert main(["train", "-f", str(disk.path / "logs"), "-tb", "", "--verbose", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--log-folder must be a folder that can be written" in err


@pytest.mark.slow
@pytest.mark.parametrize("free_kb", [24, 40])
def test_suite_run_on_a_full_disk_stops_with_one_line_and_resumes(disk, tmp_path, free_kb):
    pytest.importorskip("ray")
    from smembed.benchmarks.suite.runner import check_tables, read_trials

    out = disk.path / "run"
    disk.leave(free_kb * 1024)
    argv = ["suite", "run", "--suite", str(TINY), "--experiments", "grid/l-room", "--algos",
            "lspi", "--seeds", "2", "--max-concurrent", "1", "--no-progress",
            "-o", str(out)]  # fmt: skip
    done = _smembed(*argv, cwd=tmp_path)
    disk.free_up()
    assert done.returncode == 1, (done.stdout, done.stderr[-3000:])
    last = _error_line(done)
    assert f"cannot write {out}" in last, last
    assert "; the run stopped: " in last or "the report was not written" in last, last
    if out.exists():
        _no_half_files(out)
        assert check_tables(out)[0].ok
    resume = last.rsplit("then: ", 1)[-1] if "then: " in last else None
    if resume is not None:  # the run stopped: the printed command finishes it
        again = _smembed(*shlex.split(resume)[1:], cwd=tmp_path)
        assert again.returncode == 0, again.stderr[-3000:]
    else:  # the trials were done, the report did not fit: it says how to write it
        again = _smembed("suite", "report", str(out), cwd=tmp_path)
        assert again.returncode == 0, again.stderr[-3000:]
    trials = read_trials(out)
    assert len(trials) == 6 and {t["status"] for t in trials.values()} == {"done"}
    assert check_tables(out)[0].ok


# -- simulated: a write that raises ENOSPC (where no tmpfs can be mounted too) ---------------------
def test_a_simulated_full_disk_during_a_report_leaves_the_previous_one(
    tmp_path, capsys, monkeypatch
):
    from smembed.embedding import figures

    folder = _synthetic_run(tmp_path / "run")
    assert main(["suite", "report", str(folder), "--reps", "50"]) == 0
    capsys.readouterr()  # the note that a folder from before fingerprints is taken as it is
    before = _tree(folder)

    def full(fig, path, **kwargs):  # half a PNG gets out, then the disk is full
        Path(path).write_bytes(b"\x89PNG half")
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(figures, "save_figure", full)
    assert main(["suite", "report", str(folder), "--reps", "50"]) == 1
    err = _last_line(capsys.readouterr().err)
    assert err.startswith(f"smembed: error: cannot write {folder / 'iqm.png'}: No space left")
    assert _tree(folder) == before


def test_a_simulated_full_disk_while_appending_a_row_cuts_nothing(tmp_path):
    from smembed.benchmarks.suite.results import ResultsTable

    table = ResultsTable(tmp_path / "results.csv")
    table.add({"trial": "t", "checkpoint": 0, "procrustes_error": 0.5})
    before = (tmp_path / "results.csv").read_bytes()
    real_write = os.write

    def half(fd, data):  # half a row gets out, then the disk is full
        if len(data) > 4:
            return real_write(fd, bytes(data[: len(data) // 2]))
        raise OSError(errno.ENOSPC, "No space left on device")

    os.write = half
    try:
        with pytest.raises(OSError) as info:
            table.add({"trial": "t", "checkpoint": 1, "procrustes_error": 0.25})
    finally:
        os.write = real_write
    assert info.value.filename == str(tmp_path / "results.csv")
    assert (tmp_path / "results.csv").read_bytes() == before and len(table.rows) == 1
