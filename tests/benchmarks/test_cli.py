import re
import subprocess
import sys

import pytest

from smembed.benchmarks.bench import env as bench_env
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
    cells = {}
    for line in out.splitlines():
        parts = [p.strip() for p in line.split("|")[1:-1]]
        if len(parts) == 3 and parts[1].replace(",", "").isdigit():
            cells[parts[0]] = (float(parts[1].replace(",", "")), float(parts[2]))
    peer, _ = cells["FrozenLake-v1 (peer)"]
    assert cells["FrozenLake-v1 (peer)"][1] == 1.0
    rate, ratio = cells["GridWorld-v0 open"]
    # The ratio is ours over the peer's rate, as printed (to the rounding of the printed rates):
    # the peer's over ours, or a ratio of other rows, would be off by far more.
    assert rate > 0 and ratio == pytest.approx(rate / peer, abs=0.006)


def test_demo_writes_png(tmp_path):
    import cv2
    import numpy as np

    from smembed.envs import GridWorldEnv
    from smembed.envs.grid_world import _COLORS

    out = tmp_path / "g.png"
    code = subprocess.run(
        [sys.executable, "-m", "benchmarks", "demo", "--layout", "barrier", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert code.returncode == 0, code.stderr
    assert "random rollout" in code.stdout
    picture = cv2.imread(str(out))[..., ::-1]  # RGB
    env = GridWorldEnv(layout="barrier")
    k = env.cell_size
    # The picture is the layout asked for: its walls are exactly the layout's, cell by cell (a
    # blank picture, another layout or a wrong scale fails), and the rollout's path is drawn.
    assert picture.shape == (env.free.shape[0] * k, env.free.shape[1] * k, 3)
    walls = np.all(picture == _COLORS["wall"], axis=-1)
    np.testing.assert_array_equal(walls, np.kron(~env.free, np.ones((k, k), bool)))
    assert walls.any() and np.all(picture == (40, 90, 220), axis=-1).sum() >= k


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["bench", "env", "--steps", "0"], r"--steps and --repeats must be >= 1; got 0"),
        (["bench", "mds", "--repeats", "0"], r"--repeats and --k must be >= 1"),
        (["bench", "dtw", "--n", "1"], r"every n >= 2"),
        (["bench", "lspi", "--sizes", "1"], r"sizes must be ints >= 2; got \[1\]"),
        (["bench", "scale", "--eye-n", "3"], r"eye_n and accuracy_n must be >= 10"),
        (["bench", "cold", "--repeats", "0"], r"repeats must be >= 1; got 0"),
    ],
    ids=["env", "mds", "dtw", "lspi", "scale", "cold"],
)
def test_bad_bench_flags_exit_2_with_one_line_and_print_nothing(argv, match, capsys):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("smembed: error: ") and captured.err.count("\n") == 1
    assert re.search(match, captured.err), captured.err


def test_a_reader_that_leaves_early_gets_no_traceback():
    """`smembed suite list | true`: the reader is gone before the first write; exit quietly."""
    import subprocess
    import sys

    cmd = f"{sys.executable} -m smembed.benchmarks suite list | true"
    done = subprocess.run(["bash", "-c", f"set -o pipefail; {cmd}"], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr, done.stderr
    assert done.returncode == 1  # as a reader that left: no output was read
