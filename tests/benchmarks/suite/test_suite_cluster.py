"""The suite on a real two-node Ray cluster on this machine (issue 22): ``ray start`` twice.

A head and a second node, one CPU each, both on 127.0.0.1 with ports of their own and a temp
folder of their own (so no other ``ray.init()`` on this machine finds them), are started with
the venv's ``ray`` CLI in ``--block`` mode and stopped at teardown by their process ids, even
when the test fails. ``smembed suite run --address`` runs a tiny suite on them; its trials must
have run on both nodes (the node ids in ``trials.csv``) and score exactly as a local run does.
"""

import csv
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from smembed.benchmarks.suite.runner import read_trials

pytest.importorskip("ray")
pytestmark = pytest.mark.slow

# The venv's ``ray`` CLI (``.venv/bin/ray`` runs exactly this module) through this Python, so
# that the nodes and their workers run this interpreter and this checkout even in a venv copied
# from elsewhere (whose console scripts' first line names the other Python).
RAY = [sys.executable, "-m", "ray.scripts.scripts"]
TINY = Path(__file__).with_name("tiny.yml")
SUITE = ["--suite", str(TINY), "--experiments", "grid/l-room", "--algos", "lspi", "--seeds", "2"]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ports(*flags):
    return [x for flag in flags for x in (flag, str(free_port()))]


def _stop(proc):
    """Stop a ``ray start --block`` (it stops the processes it started) and its group."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # anything of its session still alive
    except ProcessLookupError:
        pass
    proc.wait()


def _leftovers(folder):
    """Ray processes started here that outlived their ``ray start`` (they name our folder)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and entry.name != str(os.getpid()):
            try:
                cmdline = (entry / "cmdline").read_bytes()
            except OSError:
                continue
            if str(folder).encode() in cmdline:
                pids.append(int(entry.name))
    return pids


@pytest.fixture(scope="module")
def cluster():
    """A head and a worker node of 1 CPU each; yields (address, node ids)."""
    tmp = Path(tempfile.mkdtemp(prefix="rc-", dir="/tmp"))  # short: Ray's unix socket paths
    # Token authentication of our own, as a real cluster has it (Ray >= 2.52): the nodes and
    # the driver read this file. Without it, `ray start --head` enables authentication when
    # ~/.ray/auth_token exists, which an embedded ray.init() of another test may be writing at
    # that moment (seen in CI: "Token authentication is enabled but no authentication token
    # was found").
    token = tmp / "auth_token"
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    env = {**os.environ, "RAY_TMPDIR": str(tmp), "RAY_USE_RANDOM_PORTS": "1",
           "RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN_PATH": str(token)}  # fmt: skip
    port = free_port()
    address = f"127.0.0.1:{port}"

    def node(*flags):
        """``ray start`` of one node: 1 CPU, 127.0.0.1, ports of its own, blocking."""
        own = ("--node-manager-port", "--object-manager-port", "--metrics-export-port",
               "--dashboard-agent-listen-port", "--dashboard-agent-grpc-port",
               "--runtime-env-agent-port")  # fmt: skip
        return [*RAY, "start", *flags, "--num-cpus", "1", "--node-ip-address", "127.0.0.1",
                "--block", "--disable-usage-stats", "--object-store-memory", str(80 * 2**20),
                *_ports(*own)]  # fmt: skip

    procs = []
    logs = []

    def start(cmd, name):
        log = open(tmp / f"{name}.log", "w")
        logs.append(log)
        proc = subprocess.Popen(
            cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
        procs.append(proc)

    try:
        head = ["--head", "--port", str(port), "--include-dashboard", "false",
                "--temp-dir", str(tmp / "head"), *_ports("--ray-client-server-port")]  # fmt: skip
        start(node(*head), "head")
        _wait_for_port(port, procs[0], tmp / "head.log")
        # The worker's ports are free when drawn, but a test running beside this one may take
        # one before `ray start` binds it (seen once in CI: the worker never joined). A worker
        # that exits before it joins is started again on fresh ports, twice at most.
        for attempt in range(3):
            name = f"worker-{attempt}"
            start(node("--address", address, "--temp-dir", str(tmp / name)), name)
            nodes = _wait_for_nodes(address, 2, env, procs[-1], tmp / f"{name}.log")
            if nodes is not None:
                break
        else:
            log = (tmp / f"{name}.log").read_text()[-2000:]
            raise AssertionError(f"no worker joined {address}; the last one's log ends: {log}")
        yield address, nodes, env
    finally:
        for proc in reversed(procs):
            _stop(proc)
        for pid in _leftovers(tmp):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        for log in logs:
            log.close()
        shutil.rmtree(tmp, ignore_errors=True)


def _wait_for_port(port, proc, log, timeout=120):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, log.read_text()
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1):
                return
        except OSError:
            time.sleep(0.5)
    raise AssertionError(f"the head did not answer on {port}: {log.read_text()}")


def _wait_for_nodes(address, n, env, worker, log, timeout=120):
    """Return the ids of the cluster's nodes once ``n`` are alive; None if ``worker`` exited."""
    code = (
        "import ray, sys; ray.init(address=sys.argv[1], log_to_driver=False);"
        "print(' '.join(x['NodeID'] for x in ray.nodes() if x['Alive']))"
    )
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        out = subprocess.run([sys.executable, "-c", code, address], env=env, text=True,
                             capture_output=True, timeout=60)  # fmt: skip
        nodes = out.stdout.split()
        if len(nodes) >= n:
            return set(nodes)
        if worker.poll() is not None:
            return None
        time.sleep(1)
    raise AssertionError(
        f"fewer than {n} nodes joined {address}; the worker's log ends: {log.read_text()[-2000:]}"
    )


def _suite(out, *flags, env=None):
    cmd = [sys.executable, "-m", "smembed.benchmarks", "suite", "run", *SUITE, "-o", str(out),
           "--no-progress", *flags]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    with open(out / "scores.csv", newline="") as f:
        scores = sorted(csv.DictReader(f), key=lambda r: (r["algo"], r["seed"]))
    return scores, read_trials(out)


def test_the_suite_on_two_nodes_uses_both_and_scores_as_a_local_run(cluster, tmp_path):
    address, nodes, env = cluster
    on_cluster, trials = _suite(tmp_path / "cluster", "--address", address, env=env)
    assert len(trials) == 6 and {t["status"] for t in trials.values()} == {"done"}
    assert {t["node"] for t in trials.values()} == nodes  # every trial on one of them; both used
    local, local_trials = _suite(tmp_path / "local")
    assert {t["node"] for t in local_trials.values()}.isdisjoint(nodes)
    assert len(on_cluster) == 6 and on_cluster == local


def test_a_driver_without_the_token_is_refused_in_one_line_before_a_file(cluster, tmp_path):
    address, _, env = cluster
    home = tmp_path / "home"  # no ~/.ray/auth_token there, and no RAY_AUTH_TOKEN_PATH
    home.mkdir()
    bare = {k: v for k, v in env.items() if not k.startswith("RAY_AUTH")} | {"HOME": str(home)}
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "smembed.benchmarks", "suite", "run", *SUITE, "-o", str(out),
           "--no-progress", "--address", address]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=bare)
    assert done.returncode == 2, done.stderr[-3000:]
    (line,) = [ln for ln in done.stderr.splitlines() if ln.startswith("smembed: error:")]
    assert f"--address {address!r} refused this driver" in line and "RAY_AUTH_TOKEN_PATH" in line
    assert "Traceback" not in done.stderr
    assert not out.exists()  # nothing written: the same command runs once the token is there
