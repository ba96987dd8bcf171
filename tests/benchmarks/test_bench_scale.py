import pytest

from smembed.benchmarks import bench_scale


def test_tiny_scale_bench_runs_every_case_and_prints_the_tables(capsys):
    config = bench_scale.Config(
        eye_n=40, image_side=70, grid_side=6, accuracy_n=40, landmarks=[5, 12], n_landmarks=10
    )
    results = bench_scale.main(config)
    eye, grid, acc = results["eye"], results["grid"], results["accuracy"]
    assert eye["n"] == 40 and eye["landmark"]["L"] == 10
    assert grid["n"] == 35 and grid["reached"] == 1.0
    assert "error" in eye["full"] and "error" in grid["full"]  # small: the full method fits
    assert [r["L"] for r in acc["rows"]] == [5, 12]  # the default L = 200 exceeds n = 40
    assert all(0.0 <= r["error"] <= 1.0 for r in acc["rows"])
    for stage in ("env", "starts", "rollout"):
        assert eye["stages"][stage] >= 0.0
    bench_scale._print(results)  # what run prints per case
    out = capsys.readouterr().out
    assert "| RovingEye" in out and "| GridWorld" in out and "within 0.02" in out


def test_bad_sizes_are_named():
    with pytest.raises(ValueError, match="eye_n and accuracy_n must be >= 10"):
        bench_scale.main(bench_scale.Config(eye_n=3))
