import sys

import pytest

from smembed.benchmarks.bench import dtw as bench_dtw
from smembed.benchmarks.cli import main


def test_bench_dtw_prints_table(capsys):
    pytest.importorskip("dtaidistance")
    assert main(["bench", "dtw", "--n", "30", "60", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "first call of pairwise_dtw" in out and "numba cache" in out
    rows = [
        line.split("|")
        for line in out.splitlines()
        if line.startswith("| 30 ") or line.startswith("| 60 ")
    ]
    assert [r[1].strip() for r in rows] == ["30", "60"]
    for r in rows:
        assert float(r[6]) > 0  # ratio
        assert float(r[7]) > 0  # CPU-time ratio
        assert float(r[8]) <= 1e-12  # max relative difference to dtaidistance


def test_bench_dtw_main_returns_rows():
    pytest.importorskip("dtaidistance")
    result = bench_dtw.main(bench_dtw.Config(n=[20], repeats=1, min_len=2, max_len=5))
    (row,) = result["rows"]
    assert row["n"] == 20 and row["ours_s"] > 0 and row["max_rel_diff"] <= 1e-12
    assert result["cache"] in {"hit", "miss"}


def test_bench_dtw_without_dtaidistance(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "dtaidistance", None)  # makes the import fail
    assert main(["bench", "dtw", "--n", "20", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "dtaidistance is not installed" in out and "pip install" in out
    assert "| 20 " in out


def test_bench_dtw_rejects_bad_config():
    with pytest.raises(ValueError, match="every n >= 2"):
        bench_dtw.main(bench_dtw.Config(n=[1]))
