from smembed.benchmarks.cli import main


def test_bench_mds_prints_both_and_the_ratio(capsys):
    assert main(["bench", "mds", "--n", "60", "80", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "sklearn ClassicalMDS s" in out and "ours top-k s" in out
    last = [c.strip() for c in out.strip().splitlines()[-1].split("|")[1:-1]]
    assert last[0] == "80"
    times = [float(last[i]) for i in (1, 2, 5)]
    ratios = [float(last[i]) for i in (3, 4, 6, 7)]
    assert min(times) > 0 and min(ratios) >= 0  # timings are noisy: no speed claim here
    assert float(last[8]) < 1e-8  # the embeddings agree
