"""The shared machinery of issue 31: how a command stops on a signal, locks, sets of files.

Real signals, sent to this process (``os.kill(os.getpid(), ...)``); a full disk simulated by a
write that raises ``ENOSPC`` (the real tmpfs cases are in ``test_disk_faults.py``).
"""

import errno
import os
import signal
import subprocess
import sys
import time

import pytest

from smembed.benchmarks.common import io
from smembed.benchmarks.common.errors import OutputError
from smembed.benchmarks.common.signals import Interrupted, StopOnSignal, hold_signals


def _signal_self(signum=signal.SIGTERM):
    os.kill(os.getpid(), signum)
    time.sleep(2)  # the handler runs before this ends, or not at all


# -- StopOnSignal's three kinds of scope ------------------------------------------------------
def test_a_stop_now_scope_raises_at_once_and_restores_the_handlers():
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    t0 = time.perf_counter()
    with pytest.raises(Interrupted) as info, StopOnSignal(raises=True):
        _signal_self()
    assert time.perf_counter() - t0 < 1.5  # raised where it was, not after the sleep
    assert info.value.exit_code == 143 and info.value.line() == "stopped by SIGTERM"
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


def test_hold_delays_the_stop_to_the_end_of_the_block():
    done = []
    with pytest.raises(Interrupted), StopOnSignal(raises=True):
        with hold_signals():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)
            done.append("the held block ran to its end")
        done.append("never")
    assert done == ["the held block ran to its end"]


def test_a_next_step_scope_only_records_and_a_whole_scope_ends_the_work_after_it(capsys):
    after = []
    with pytest.raises(Interrupted) as info, StopOnSignal(whole=True):
        with StopOnSignal() as inner:  # training: stops at its next step, saves, returns
            _signal_self(signal.SIGINT)
            assert inner.signum == signal.SIGINT
            after.append("saved")
        after.append("the next seed")  # never: the whole scope ended the work
    assert after == ["saved"] and info.value.exit_code == 130
    assert capsys.readouterr().err == ""  # the one line is the catcher's, not the scopes'


def test_a_next_step_scope_alone_says_what_it_does_and_raises_nothing(capsys):
    with StopOnSignal() as stop:
        _signal_self()
        _signal_self()  # a second one: "already stopping"
    assert stop.signum == signal.SIGTERM
    err = capsys.readouterr().err.splitlines()
    assert err == [
        "SIGTERM: stopping at the next step and saving",
        "SIGTERM: already stopping; the save is not interrupted",
    ]


def test_a_next_step_scope_inside_a_stop_now_one_leaves_the_command_its_result():
    with StopOnSignal(raises=True):  # `smembed train`: training saves and reports itself
        with StopOnSignal() as stop:
            _signal_self()
        assert stop.signum == signal.SIGTERM  # no Interrupted: the command returns 143


# -- one write for a set of files ----------------------------------------------------------------
def _tree(folder):
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and ".previous" not in p.parts
    }


def test_replacing_outputs_keeps_the_old_set_until_the_new_one_is_whole(tmp_path):
    out = tmp_path / "exp"
    out.mkdir()
    (out / "summary.md").write_text("old verdict")
    (out / "table.csv").write_text("old")
    (out / "mine.txt").write_text("a file of the user's")
    (out / "cache").mkdir()
    (out / "cache" / "run.pkl").write_text("kept")
    before = _tree(out)
    with pytest.raises(Interrupted), StopOnSignal(raises=True):
        with io.replacing_outputs(out, keep=lambda n: n == "cache"):
            (out / "table.csv").write_text("new, of a part of the seeds")
            (out / "cache" / "run2.pkl").write_text("a whole training, cached")
            _signal_self()
            (out / "summary.md").write_text("a verdict of the part that ran")
    after = _tree(out)
    assert after.pop("cache/run2.pkl") == b"a whole training, cached"
    assert after == before and not (out / ".previous").exists()
    with io.replacing_outputs(out, keep=lambda n: n == "cache"):
        (out / "table.csv").write_text("new")
        (out / "summary.md").write_text("new verdict")
    assert (out / "summary.md").read_text() == "new verdict"
    assert (out / "mine.txt").read_text() == "a file of the user's"  # not rewritten: stays


def test_a_set_left_half_by_a_killed_process_is_put_back_first(tmp_path):
    out = tmp_path / "exp"
    (out / ".previous").mkdir(parents=True)
    (out / ".previous" / "summary.md").write_text("old verdict")
    (out / "table.csv").write_text("half of a new set")  # the killed process's
    with pytest.raises(RuntimeError), io.replacing_outputs(out):
        assert not (out / "table.csv").exists() and not (out / "summary.md").exists()
        raise RuntimeError
    assert _tree(out) == {"summary.md": b"old verdict"}


# -- atomic writes on a full disk ---------------------------------------------------------------
def test_a_refused_write_leaves_no_temporary_file_and_names_its_target(tmp_path, monkeypatch):
    real_fsync = os.fsync

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    for write in (
        lambda: io.write_text_atomic(tmp_path / "run.json", "{}"),
        lambda: io.write_csv_atomic(tmp_path / "trials.csv", ["a"], [{"a": 1}]),
        lambda: io.write_status(tmp_path, "completed"),
    ):
        with pytest.raises(OSError) as info:
            write()
        assert info.value.errno == errno.ENOSPC
        assert info.value.filename in {str(tmp_path / n) for n in ("run.json", "trials.csv",
                                                                   "status.yml")}  # fmt: skip
        assert list(tmp_path.iterdir()) == []  # no .tmp, no 0-byte file
    monkeypatch.setattr(os, "fsync", real_fsync)
    line = str(io.output_error(info.value, "the run goes on"))
    assert line == (
        f"cannot write {tmp_path / 'status.yml'}: No space left on device (ENOSPC); the run goes on"
    )
    assert isinstance(io.output_error(info.value), OutputError)


# -- the folder lock ----------------------------------------------------------------------------
def test_a_second_writer_is_refused_naming_the_holder_and_a_dead_ones_lock_is_taken(tmp_path):
    import socket

    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; sys.stdin.read(); time.sleep(60)"],
        stdin=subprocess.PIPE,
    )
    try:
        (tmp_path / ".lock").write_text(
            f'{{"pid": {holder.pid}, "host": "{socket.gethostname()}", "since": "t0", '
            '"command": "smembed suite run -o run"}\n'
        )
        lock = io.FolderLock(tmp_path, "smembed suite run -o run", "-o run")
        with pytest.raises(OutputError) as info:
            lock.acquire()
        assert f"-o run is being written by pid {holder.pid} on {socket.gethostname()}" in str(
            info.value
        )
        assert "smembed suite run -o run" in str(info.value)
    finally:
        holder.kill()
        holder.wait()
    note = lock.acquire()  # the holder is gone: its lock is taken over, with a note
    assert note is not None and f"took over the lock of pid {holder.pid}" in note
    assert lock.holder()["pid"] == os.getpid()
    lock.release()
    assert not (tmp_path / ".lock").exists() and list(tmp_path.iterdir()) == []


def test_a_lock_of_another_host_is_never_taken_over(tmp_path):
    (tmp_path / ".lock").write_text('{"pid": 1, "host": "elsewhere", "since": "t0"}\n')
    with pytest.raises(OutputError, match=r"pid 1 on elsewhere .* delete .*\.lock"):
        io.FolderLock(tmp_path, "x", "-o run").acquire()
