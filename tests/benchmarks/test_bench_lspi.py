import importlib.util

import pytest

from smembed.benchmarks.bench import lspi as bench_lspi
from smembed.benchmarks.cli import main

HAS_PEER = importlib.util.find_spec("mushroom_rl") is not None


def rows(out):
    return [line for line in out.splitlines() if line.startswith("| ") and "x" in line[:8]]


def test_bench_lspi_prints_a_row_per_size(capsys):
    assert main(["bench", "lspi", "--sizes", "4", "5", "--samples", "800", "800"]) == 0
    out = capsys.readouterr().out
    table = rows(out)
    assert [r.split("|")[1].strip() for r in table] == ["4x4", "5x5"]
    assert all(r.split("|")[7].strip() == "yes" for r in table)  # optimal greedy policy
    if HAS_PEER:
        assert all(float(r.split("|")[11].strip().rstrip("x")) > 0 for r in table)
    else:
        assert bench_lspi.PEER_INSTALL in out


def test_bench_lspi_guards_the_peer_memory(capsys):
    assert main(["bench", "lspi", "--sizes", "4", "--samples", "500", "--peer-max-gib", "0"]) == 0
    out = capsys.readouterr().out
    assert ("skipped: needs ~0 GiB" in out) if HAS_PEER else ("not installed" in out)


def test_peer_memory_estimate():
    # 200k samples x 6400 states x (2 + 3 * 4) float64 arrays
    assert bench_lspi.peer_gib(200_000, 6400, 4) == pytest.approx(133.5, abs=0.1)


def test_bad_config():
    with pytest.raises(ValueError, match="samples must give one positive count per size"):
        bench_lspi.Config(sizes=[10, 20], samples=[5])
    with pytest.raises(ValueError, match="sizes must be ints >= 2"):
        bench_lspi.Config(sizes=[1])


def test_bench_lspi_without_the_peer_says_how_to_install(capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "mushroom_rl", None)  # import fails as if absent
    assert main(["bench", "lspi", "--sizes", "4", "--samples", "500"]) == 0
    out = capsys.readouterr().out
    assert "not installed" in out and bench_lspi.PEER_INSTALL in out
