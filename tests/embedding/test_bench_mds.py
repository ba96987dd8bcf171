import types

from smembed.benchmarks.bench import mds as bench_mds
from smembed.benchmarks.cli import main


def _last_row(out):
    return [c.strip() for c in out.strip().splitlines()[-1].split("|")[1:-1]]


def test_bench_mds_prints_both_and_the_embeddings_agree(capsys):
    assert main(["bench", "mds", "--n", "60", "80", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "sklearn ClassicalMDS s" in out and "ours top-k s" in out
    last = _last_row(out)
    assert last[0] == "80"
    assert float(last[8]) < 1e-8  # the embeddings agree (timings are noisy: no speed claim)


def test_the_ratios_are_the_peer_time_over_ours(monkeypatch, capsys):
    # (wall, CPU) seconds of the peer, ours top-k and ours + scree, as _interleaved returns them
    fixed = [(0.2, 0.3), (0.01, 0.02), (0.05, 0.06)]

    def once(fns, repeats):  # run each once (the table compares the embeddings), fixed times
        for fn in fns:
            fn()
        return fixed

    monkeypatch.setattr(bench_mds, "_interleaved", once)
    assert main(["bench", "mds", "--n", "60", "--repeats", "1"]) == 0
    last = _last_row(capsys.readouterr().out)
    assert last[1:8] == ["0.200", "0.0100", "20.0", "15.0", "0.0500", "4.0", "5.0"]


def test_interleaved_takes_the_median_of_each_function_after_a_warm_up(monkeypatch):
    now = {"wall": 0.0, "cpu": 0.0}
    clock = types.SimpleNamespace(perf_counter=lambda: now["wall"], process_time=lambda: now["cpu"])
    monkeypatch.setattr(bench_mds, "time", clock)
    costs = {"a": iter([9.0, 1.0, 3.0, 2.0]), "b": iter([9.0, 5.0, 4.0, 6.0])}  # warm-up first

    def work(name):
        def fn():
            step = next(costs[name])
            now["wall"] += step
            now["cpu"] += step / 2

        return fn

    assert bench_mds._interleaved([work("a"), work("b")], repeats=3) == [(2.0, 1.0), (5.0, 2.5)]
