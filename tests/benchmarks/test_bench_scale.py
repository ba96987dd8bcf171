import re

import pytest

from smembed.benchmarks.bench import cold as bench_cold
from smembed.benchmarks.bench import scale as bench_scale
from smembed.benchmarks.cli.readme import performance_block


def test_tiny_scale_bench_runs_every_case_and_prints_the_tables(capsys):
    config = bench_scale.Config(
        eye_n=40,
        image_side=70,
        grid_side=6,
        accuracy_n=40,
        landmarks=[5, 40],
        n_landmarks=10,
        cases=["eye", "grid", "accuracy"],
    )
    results = bench_scale.main(config)
    eye, grid, acc = results["eye"], results["grid"], results["accuracy"]
    assert eye["n"] == 40 and eye["landmark"]["L"] == 10 and eye["landmark"]["draws"] == 3
    assert 10 < eye["landmark"]["all_L"] <= 30  # three draws of 10, pooled
    assert grid["n"] == 35 and grid["reached"] == 1.0
    assert "error" in eye["full"] and "error" in grid["full"]  # small: the full method fits
    assert [r["L"] for r in acc["rows"]] == [5, 40]  # the default L = 200 exceeds n = 40
    # Every start a landmark: landmark MDS is classical MDS, so its error is the full method's.
    assert acc["rows"][-1]["error"] == pytest.approx(acc["full"]["error"], abs=1e-9)
    # The stages are parts of the run, timed apart (not running totals).
    assert set(eye["stages"]) == {"env", "starts", "rollout"}
    assert sum(eye["stages"].values()) <= eye["total_s"]
    bench_scale._print(results)  # what run prints per case
    out = capsys.readouterr().out
    assert "| RovingEye" in out and "| GridWorld" in out and "within 0.02" in out


def test_readme_performance_block_copies_what_the_benches_printed(tmp_path, capsys):
    """The README's figures are cut from the printed tables, cell for cell."""
    assert performance_block(tmp_path).startswith("_Not recorded")
    config = bench_scale.Config(eye_n=30, image_side=60, grid_side=5, accuracy_n=30,
                                landmarks=[8], n_landmarks=8,
                                cases=["eye", "grid", "accuracy"])  # fmt: skip
    print("machine: 7 CPUs (Made-up CPU); one run per case; seconds")
    bench_scale._print(bench_scale.main(config))
    (tmp_path / "bench").mkdir()
    (tmp_path / "bench" / "scale.txt").write_text(capsys.readouterr().out)
    settings = {"first_checkpoint_s": 1.25, "run_s": 9.5}
    cold = {name: dict(settings) for name in bench_cold.SETTINGS}
    bench_cold.print_result(bench_cold.Config(), {**cold, "extra_s": 0.4, "compiled_extra_s": 8.0})
    (tmp_path / "bench" / "cold.txt").write_text(capsys.readouterr().out)
    block = performance_block(tmp_path)
    assert "on 7 CPUs (Made-up CPU)" in block
    printed = (tmp_path / "bench" / "scale.txt").read_text().splitlines()
    for case in ("RovingEye", "GridWorld"):
        row = next(line for line in printed if line.startswith(f"| {case} "))
        cells = [c.strip() for c in row.strip("|").split("|")]
        n, total, peak, met = cells[1], cells[11], cells[12], cells[15]
        assert f"| {case}, L = 8 | {n} | {total} | {peak} | {met} |" in block
    assert "Targets: RovingEye < 120 s and < 4 GiB, GridWorld < 60 s" in block
    assert "Accuracy at" not in block  # the default L was not among the L run
    assert "ours 0.400 s, compiled only 8.000 s (ratio 20.0); under 1.5 s: yes." in block


def test_worlds_case_prints_each_world_beside_the_full_method(tmp_path, capsys):
    config = bench_scale.Config(
        cases=["worlds"], worlds=["four-rooms-44", "eye-hills-300"], world_side=14,
        accuracy_n=60, world_seeds=2,
    )  # fmt: skip
    worlds = bench_scale.main(config)["worlds"]
    assert [w["world"] for w in worlds["worlds"]] == ["four-rooms-44", "eye-hills-300"]
    rooms = worlds["worlds"][0]
    assert rooms["n"] == 14 * 14 - (2 * 14 - 1) + 4 - 1  # cross, doors, goal
    assert rooms["reached"] == 1.0
    assert worlds["worlds"][1]["n"] == 60
    for w in worlds["worlds"]:
        assert len(w["draws"]) == 2
        for d in w["draws"]:
            assert len(d["each"]) == 3 and d["spread"] > 0  # three draws by default
            assert 0 <= d["error"] <= 1 and 0 <= d["unweighted"] <= 1
    bench_scale._print({"worlds": worlds})
    out = capsys.readouterr().out
    held = re.search(r"within 0.02 at every seed: (\d) of 2 worlds", out)
    assert held is not None
    # the README's performance block carries the count (beside the timed cases' files)
    (tmp_path / "bench").mkdir()
    (tmp_path / "bench" / "scale.txt").write_text("machine: 2 CPUs (x); seconds\n" + out)
    (tmp_path / "bench" / "cold.txt").write_text("")
    block = performance_block(tmp_path)
    assert f"within 0.02 at every seed on {held.group(1)} of 2" in block
    assert re.search(r"\| four-rooms-44 +\| 172 +\|", out)
    assert re.search(r"\| eye-hills-300 +\| 60 +\|", out)
    assert out.rstrip().endswith("worlds") and "within 0.02 at every seed:" in out


def test_bad_sizes_are_named():
    with pytest.raises(ValueError, match="eye_n and accuracy_n must be >= 10"):
        bench_scale.main(bench_scale.Config(eye_n=3))
    named = r"worlds must be names in \[.*\] and world_seeds >= 1; got worlds=\[.x.\]"
    with pytest.raises(ValueError, match=named):
        bench_scale.main(bench_scale.Config(worlds=["x"]))


def test_readme_carries_the_checkpoint_bench_cell_for_cell(tmp_path, capsys):
    from smembed.benchmarks.bench import checkpoint
    from smembed.benchmarks.cli.readme import checkpoint_lines

    stage = {"rollout": 0.03, "DTW (paper's)": 0.004}
    made_up = {
        "speeds": {"dtw": 2e9, "erp": 1e9},
        "breakdown": [
            {
                "env": env, "n_starts": 9, "mean_length": 3.0, "ours": stage,
                "limit": {k: v / 2 for k, v in stage.items()}, "whole": whole,
                "whole_limit": 0.02, "figures_inline": 0.3, "figures_handover": 0.001,
                "rollout_limit": {"env_steps": 27, "steps_per_s": 1e6, "env_s": 1e-5,
                                  "policy_s": 0.01, "predict_calls": 3},
            }
            for env, whole in (("MadeUpGrid-v0", 0.031), ("MadeUpEye-v0", 0.052))
        ],
        "training": {"MadeUpGrid-v0": {"without": 10.0, "with": 10.7, "checkpoints": 12,
                                       "embedding_s": 0.5, "first_s": 0.3,
                                       "later_s": 0.02, "in_run": 0.05,
                                       "overhead": 0.07}},
        "figures": {"figures": 3.3, "no figures": 3.0, "ratio": 1.1, "complete": True},
    }  # fmt: skip
    checkpoint.print_result(checkpoint.Config(timesteps=100), made_up)
    lines = checkpoint_lines(capsys.readouterr().out)
    (line,) = lines
    assert "MadeUpGrid 31.0 ms (1.55x limit), MadeUpEye 52.0 ms (2.60x limit)" in line
    assert "share of PPO training 7.0% (in-run 5.0%; target 10%)" in line
    assert "figures 1.10x `--no-figures`" in line
