"""Every long command on SIGINT/SIGTERM, at any moment: 130/143, one line, nothing half done.

Each case runs ``python -m smembed.benchmarks ...`` as a subprocess and sends it a real signal
(SIGINT to its process group, as Ctrl-C does, or SIGTERM to it, as ``kill`` and ``timeout``
do), at a moment given by what it has written or started (issue 31).
"""

import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "benchmarks" / "suite" / "tiny.yml"


def _start(argv, tmp_path, env=None):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp_path / "tmp"), **(env or {})}
    (tmp_path / "tmp").mkdir(exist_ok=True)
    return subprocess.Popen(
        [sys.executable, "-m", "smembed.benchmarks", *argv],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,  # its own process group, as a terminal gives it
    )  # fmt: skip


def _wait_until(proc, ready, timeout=240):
    deadline = time.monotonic() + timeout
    while not ready():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the moment never came"
        time.sleep(0.05)


def _stop(proc, signum, to_group=None):
    """Send ``signum`` (SIGINT: to the group, as Ctrl-C); return (exit status, stderr lines)."""
    group = signum == signal.SIGINT if to_group is None else to_group
    (os.killpg if group else os.kill)(proc.pid, signum)
    try:
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    # progress bars redraw a line with carriage returns: keep what each line ends as
    lines = [line.rsplit("\r", 1)[-1].strip() for line in err.splitlines()]
    return proc.returncode, [line for line in lines if line]


def _one_line(lines, signum):
    name = signal.Signals(signum).name
    assert "Traceback" not in "\n".join(lines), lines
    stopped = [line for line in lines if line.startswith(f"smembed: stopped by {name}")]
    assert len(stopped) == 1, lines
    return stopped[0]


def _tree(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


# -- a reproduction stops as a whole and writes nothing ------------------------------------------
@pytest.mark.parametrize(
    ("signum", "progress"),
    [(signal.SIGTERM, True), (signal.SIGINT, True), (signal.SIGTERM, False)],
    ids=["SIGTERM, progress bars", "Ctrl-C, progress bars", "SIGTERM, no progress bars"],
)
def test_an_interrupted_reproduction_exits_128_plus_signal_and_writes_no_verdict(
    tmp_path, signum, progress
):
    out = tmp_path / "results" / "figure1"
    out.mkdir(parents=True)
    (out / "summary.md").write_text("**Here:** held for 8/8 seeds (a complete earlier run)\n")
    (out / "figure1.csv").write_text("seed,iteration\n0,1\n")
    before = _tree(out)
    argv = ["reproduce", "figure1", "--quick", "--seeds", "8", "--output", str(out.parent)]
    proc = _start([*argv, *([] if progress else ["--no-progress"])], tmp_path)
    # the moment: the second seed's training has started (its run folder, under TMPDIR)
    _wait_until(proc, lambda: any((tmp_path / "tmp").glob("*/lspi/GridWorld-v0_2")))
    code, lines = _stop(proc, signum)
    assert code == 128 + signum, lines
    line = _one_line(lines, signum)
    assert f"reproduce figure1 wrote nothing ({out} holds its previous results)" in line
    assert not [ln for ln in lines if ln.startswith(f"{signal.Signals(signum).name}: ")], lines
    assert _tree(out) == before  # no summary, verdict or table of the part that ran
    assert [p.name for p in out.iterdir()] == [p for p in before]  # nothing kept beside


# -- start-up, and commands with no step of their own ---------------------------------------------
def _synthetic_run(folder):
    from tests.benchmarks.suite.test_leaderboard import synthetic, write_folder

    rows, trials = synthetic()
    return write_folder(folder, rows, trials)


STARTUP = {
    "train": (["train", "-n", "200000", "-f", "logs", "-tb", "", "--no-figures"], "logs"),
    "reproduce": (["reproduce", "figure1", "--quick", "--output", "results"], "results"),
    "suite run": (["suite", "run", "--suite", str(TINY), "-o", "run", "--no-report"], "run"),
    "bench": (["bench", "env", "--steps", "2000000", "--repeats", "20"], None),
}


@pytest.mark.parametrize("delay", [0.2, 1.5], ids=["while importing", "while starting"])
@pytest.mark.parametrize("command", list(STARTUP))
def test_a_signal_during_start_up_is_one_line_and_143(tmp_path, command, delay):
    argv, writes = STARTUP[command]
    proc = _start(argv, tmp_path)
    time.sleep(delay)
    code, lines = _stop(proc, signal.SIGTERM)
    assert code == 143, lines
    _one_line(lines, signal.SIGTERM)
    if writes is not None:  # nothing half written: no folder, or one that says what happened
        made = tmp_path / writes
        assert not made.exists() or not [p for p in made.rglob("*") if ".tmp" in p.name]


def test_the_bench_stops_in_its_loop_with_one_line(tmp_path):
    proc = _start(["bench", "env", "--steps", "2000000", "--repeats", "20"], tmp_path)
    time.sleep(6)  # measuring by now (imports, the warm-up)
    code, lines = _stop(proc, signal.SIGINT)
    assert code == 130, lines
    assert _one_line(lines, signal.SIGINT) == "smembed: stopped by SIGINT"


def test_a_standalone_report_on_sigterm_leaves_the_previous_report_whole(tmp_path):
    folder = _synthetic_run(tmp_path / "run")
    from smembed.benchmarks.suite.report import write_report

    write_report(folder, reps=50)  # a previous report
    before = _tree(folder)
    proc = _start(["suite", "report", str(folder), "--reps", "200000"], tmp_path)
    # the moment: the report has begun writing (its previous files moved aside)
    _wait_until(proc, lambda: (folder / ".previous").exists())
    time.sleep(0.5)
    code, lines = _stop(proc, signal.SIGTERM)
    assert code == 143, lines
    line = _one_line(lines, signal.SIGTERM)
    assert "the report was not written (its previous files are as they were)" in line
    assert f"write the report with: smembed suite report {folder}" in line
    assert _tree(folder) == before
    assert not (folder / ".previous").exists() and not (folder / ".lock").exists()


# -- Ray ------------------------------------------------------------------------------------------
def _marked(mark):
    """Processes of this machine whose environment holds ``mark`` (a run's Ray processes)."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if mark.encode() in (proc / "environ").read_bytes():
                found.append((int(proc.name), (proc / "cmdline").read_bytes().replace(b"\0", b" ")))
        except OSError:
            continue
    return found


def test_sigterm_while_ray_starts_leaves_no_ray_process(tmp_path):
    pytest.importorskip("ray")
    mark = f"SMEMBED_TEST_MARK={uuid.uuid4().hex}"
    key, value = mark.split("=")
    argv = ["suite", "run", "--suite", str(TINY), "--experiments", "grid/l-room", "--algos",
            "lspi", "--seeds", "1", "-o", "run", "--no-report"]  # fmt: skip
    # Ray's sockets live under TMPDIR, and a socket's path has at most 107 bytes
    proc = _start(argv, tmp_path, env={key: value, "TMPDIR": "/tmp"})

    def ray_starting():
        return any(b"gcs_server" in cmd or b"raylet" in cmd for _, cmd in _marked(mark))

    _wait_until(proc, ray_starting)
    code, lines = _stop(proc, signal.SIGTERM)
    assert code == 143, lines
    assert "Traceback" not in "\n".join(lines), lines
    assert any(line.startswith("smembed: stopped by SIGTERM: 0 of 3 trials") for line in lines)
    deadline = time.monotonic() + 20
    while _marked(mark) and time.monotonic() < deadline:
        time.sleep(0.5)
    left = _marked(mark)
    for pid, _ in left:  # not to leave them to the next test
        os.kill(pid, signal.SIGKILL)
    assert not left, [cmd for _, cmd in left]
    if (tmp_path / "run").exists():  # written before Ray: whole tables that a resume finishes
        shutil.rmtree(tmp_path / "run")


def test_a_report_reads_its_run_and_imports_torch_before_moving_the_previous_report(tmp_path):
    """A signal raised inside torch's C++ import aborts the process (no clean-up, exit -6, as a
    full run once saw): the report's check imports the agents before any file moves."""
    folder = _synthetic_run(tmp_path / "run")
    code = (
        "import sys\n"
        "from smembed.benchmarks.suite import report\n"
        "real = report.replacing_outputs\n"
        "def spy(*a, **k):\n"
        "    print('torch' in sys.modules, 'smembed.agents' in sys.modules, flush=True)\n"
        "    return real(*a, **k)\n"
        "report.replacing_outputs = spy\n"
        f"report.write_report({str(folder)!r}, reps=20)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
        cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["True", "True"]
