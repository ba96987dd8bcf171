"""The geometry-v1 report on synthetic rows whose scores are known by hand."""

import csv
import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from smembed.benchmarks.suite.definition import load_suite
from smembed.benchmarks.suite.report import write_report
from smembed.benchmarks.suite.scores import MIN_RUNS, competence_table

TINY_V1 = Path(__file__).with_name("tiny-v1.yml")
ROOT = Path(__file__).resolve().parents[3]
E = "grid/zigzag"
#: the random walk's errors on every seed: the scale's zero
E_RANDOM = {"graded_error": 0.8, "procrustes_error": 0.9}


def _row(algo, seed, ckpt, steps, quality, graded, procrustes, draw=None, score=None):
    row = {
        "trial": f"{E}|{algo}|{seed}",
        "attempt": "x",
        "experiment": E,
        "algo": algo,
        "seed": str(seed),
        "budget": "600",
        "checkpoint": str(ckpt),
        "timesteps": str(steps),
        "optimality": str(quality),
        "success_rate": str(quality),
        "mean_score": "" if score is None else str(score),
        "graded_error": str(graded),
        "procrustes_error": str(procrustes),
        "draw": "" if draw is None else str(draw),
    }
    return row


def _learner(algo, seed, quality, graded):
    """A learner's rows: checkpoints every 100 steps; procrustes = graded + 0.05."""
    return [
        _row(algo, seed, i, 100 * i, q, g, g + 0.05)
        for i, (q, g) in enumerate(zip(quality, graded, strict=True))
    ]


def synthetic(band_errors=(0.10, 0.14, 0.18), fast_graded=0.2, slow_graded=0.16):
    """Rows and trials of a run on 5 seeds with known answers.

    - ``fast``: competent at checkpoint 1 (100 steps) on every seed, graded error there
      ``fast_graded`` (score 1 - fast_graded / 0.8), final 0.12;
    - ``slow``: competent at checkpoint 3 (300 steps) on every seed, error ``slow_graded``;
    - ``never``: quality stays at 0.5: never competent, censored at 300;
    - ``some``: competent on seeds 0-2 only (3 of 5: too few runs for a verdict).
    """
    rows = []
    for seed in range(5):
        rows.append(_row("random", seed, 0, 0, 0.05, *E_RANDOM.values()))
        rows.append(_row("oracle", seed, 0, 0, 1.0, 0.1, 0.2))
        for k, err in enumerate(band_errors):
            rows.append(_row("optimal", seed, 0, 0, 1.0, err, err + 0.05, draw=k))
        rows += _learner("fast", seed, [0.2, 0.95, 0.97, 1.0], [0.7, fast_graded, 0.15, 0.12])
        rows += _learner("slow", seed, [0.1, 0.3, 0.6, 0.92], [0.8, 0.6, 0.3, slow_graded])
        rows += _learner("never", seed, [0.1, 0.3, 0.5, 0.5], [0.8, 0.6, 0.5, 0.4])
        q = [0.1, 0.9, 0.9, 0.9] if seed < 3 else [0.1, 0.2, 0.2, 0.2]
        rows += _learner("some", seed, q, [0.8, 0.1, 0.1, 0.1])
    trials = {
        r["trial"]: {"trial": r["trial"], "experiment": E, "algo": r["algo"], "seed": r["seed"],
                     "status": "done"}
        for r in rows
    }  # fmt: skip
    return rows, trials


def write_folder(folder, rows, trials, suite_file=TINY_V1):
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(suite_file, folder / "suite.yml")
    columns = list(rows[0])
    with open(folder / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    from smembed.benchmarks.suite.integrity import checksum
    from smembed.benchmarks.suite.runner import write_trials

    # each trial records its rows' count and checksum, as a real run's trials.csv does
    recorded = {}
    for tid, t in trials.items():
        mine = [r for r in rows if r["trial"] == tid]
        recorded[tid] = {"n_rows": len(mine), "checksum": checksum(mine), **t}
    write_trials(folder, recorded)
    (folder / "run.json").write_text(json.dumps({"suite": "tiny-comp-v1", "planned": len(trials)}))
    return folder


def by(scores, algo, seed=0, draw=""):
    return next(s for s in scores if s["algo"] == algo and s["seed"] == seed and s["draw"] == draw)


def test_competence_steps_and_geometry_at_competence_are_read_from_the_rows():
    rows, trials = synthetic()
    scores = competence_table(rows, trials, load_suite(TINY_V1))
    fast = by(scores, "fast")
    assert fast["competent"] and fast["competence_checkpoint"] == 1
    assert fast["steps_to_competence"] == 100
    assert fast["geometry_score"] == pytest.approx(1 - 0.2 / 0.8)  # at competence, not final
    assert fast["final_geometry_score"] == pytest.approx(1 - 0.12 / 0.8)
    assert fast["score_procrustes_error"] == pytest.approx(1 - 0.25 / 0.9)
    never = by(scores, "never")
    assert not never["competent"] and never["censored_at"] == 300
    assert math.isnan(never["steps_to_competence"]) and math.isnan(never["geometry_score"])
    assert math.isnan(never["final_geometry_score"])
    assert never["final_graded_error"] == pytest.approx(0.4)  # final error stays a column
    # the band: one run per draw, scored like the others; the random walk is 0 by construction
    draws = [s for s in scores if s["algo"] == "optimal" and s["seed"] == 2]
    assert sorted(s["draw"] for s in draws) == [0, 1, 2]
    assert sorted(s["geometry_score"] for s in draws) == pytest.approx([0.775, 0.825, 0.875])
    assert by(scores, "random")["geometry_score"] == 0.0


def test_normalized_score_is_between_the_random_walk_and_the_oracle_of_the_same_seed():
    suite = load_suite(TINY_V1)
    exp = suite.experiments[E]
    from dataclasses import replace

    suite = replace(suite, experiments={E: replace(exp, quality="normalized_score",
                                                   competence=0.9)})  # fmt: skip
    rows = [
        _row("random", 0, 0, 0, 0, 0.8, 0.9, score=0.1),
        _row("oracle", 0, 0, 0, 1, 0.1, 0.2, score=0.6),
        _row("random", 1, 0, 0, 0, 0.8, 0.9, score=0.2),
        _row("oracle", 1, 0, 0, 1, 0.1, 0.2, score=0.4),
        *[_row("l", 0, i, 100 * i, 0, 0.5, 0.5, score=s) for i, s in enumerate([0.1, 0.5, 0.6])],
        *[_row("l", 1, i, 100 * i, 0, 0.5, 0.5, score=s) for i, s in enumerate([0.1, 0.5, 0.6])],
    ]
    trials = {r["trial"]: {"status": "done"} for r in rows}
    scores = competence_table(rows, trials, suite)
    s0, s1 = by(scores, "l", 0), by(scores, "l", 1)
    # seed 0: (0.5 - 0.1) / 0.5 = 0.8 < 0.9, then 1.0; seed 1: (0.5 - 0.2) / 0.2 = 1.5
    assert s0["quality"] == pytest.approx(1.0) and s0["competence_checkpoint"] == 2
    assert s1["competence_checkpoint"] == 1 and s1["final_normalized_score"] == pytest.approx(2.0)
    assert by(scores, "oracle", 1)["quality"] == pytest.approx(1.0)


def read_table(path):
    """Markdown table rows of a file, as lists of cells (header first)."""
    lines = [ln for ln in path.read_text().splitlines() if ln.startswith("| ")]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in lines]


def test_v1_report_ranks_competent_runs_and_marks_the_band(tmp_path):
    rows, trials = synthetic()
    folder = write_folder(tmp_path / "run", rows, trials)
    paths = write_report(folder, reps=200)
    names = {p.name for p in paths}
    assert names >= {"leaderboard.md", "experiments.md", "summary.md", "example.md", "iqm.png",
                     "heatmap.png", "profiles.png", "steps.png", "competence.csv"}  # fmt: skip
    board = read_table(folder / "leaderboard.md")
    learners = [r[0] for r in board[1:]]
    # fast and slow are ranked (5 of 5 competent); never and some are listed, not ranked
    assert learners[:2] == ["slow", "fast"]  # slow knows more: 1 - 0.16/0.8 > 1 - 0.2/0.8
    assert "never (not ranked: too few runs)" in learners
    assert "some (not ranked: too few runs)" in learners
    assert any(n.startswith("optimal-policy band") for n in learners)
    rates = read_table(folder / "experiments.md")
    some = next(r for r in rates if r[0] == "some")
    assert some[1] == "3/5 (too few runs)" and MIN_RUNS == 5
    summary = (folder / "summary.md").read_text()
    # 0.8 - 0.75 = 0.05 < the band's width (draws 0.775..0.875): within the spread
    assert re.search(r"\| slow \| fast \| .* \| within the optimal-policy spread \|", summary)
    # the image links resolve from the summary's own folder
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", summary):
        assert (folder / link).is_file(), link
    example = (folder / "example.md").read_text()
    assert "**<- competent**" in example and "E_random = 0.800" in example


def test_a_difference_beyond_the_band_is_a_verdict(tmp_path):
    # identical band draws (no spread) and a clear gap: slow knows more than fast
    rows, trials = synthetic(band_errors=(0.1, 0.1, 0.1), fast_graded=0.4, slow_graded=0.1)
    folder = write_folder(tmp_path / "run", rows, trials)
    write_report(folder, reps=200)
    summary = (folder / "summary.md").read_text()
    assert re.search(r"\| slow \| fast \| 1\.000 \[1\.000, 1\.000\] \| \+0\.375 \| 0\.000 \| "
                     r"X knows more \|", summary)  # fmt: skip
    assert "slow knows more geometry than fast" in summary
    # slow needed 300 steps, fast 100: slow and still knows more
    world = next(r for r in read_table(folder / "summary.md") if r[0] == E)
    assert world[-1] == "yes" and "fastest fast" in world[-2]


def test_geometry_v0_results_still_report(tmp_path):
    folder = tmp_path / "suite"
    shutil.copytree(ROOT / "results" / "suite", folder)
    write_report(folder, reps=100)
    board = read_table(folder / "leaderboard.md")
    assert board[0][1] == "IQM geometry score [95% CI]"  # the v0 leaderboard
    assert board[1][0] == "lspi"
    assert "![suite](iqm.png)" in (folder / "summary.md").read_text()
    assert np.isfinite(float(board[1][1].split()[0]))


def test_a_batch_learner_needs_its_whole_budget_of_samples_to_be_competent():
    # LSPI collects its budget (600 here) before its first iteration; its timesteps count
    # iterations, so its steps to competence are the 600 samples, not the iteration number
    rows, trials = synthetic()
    lspi = [dict(r, trial=r["trial"].replace("|fast|", "|lspi|"), algo="lspi") for r in rows
            if r["algo"] == "fast"]  # fmt: skip
    for r in lspi:
        r["timesteps"] = r["checkpoint"]
        trials[r["trial"]] = {"status": "done"}
    scores = competence_table(rows + lspi, trials, load_suite(TINY_V1))
    assert by(scores, "lspi")["steps_to_competence"] == 600
    assert by(scores, "fast")["steps_to_competence"] == 100  # an SB3-style learner: as recorded


def test_the_iqm_figure_says_why_a_learner_has_no_bar():
    """A learner with runs but too few competent ones, and one skipped everywhere, read apart."""
    from smembed.benchmarks.suite.definition import load_suite
    from smembed.benchmarks.suite.leaderboard import aggregate, build
    from smembed.benchmarks.suite.leaderboard.figures import _no_bar
    from smembed.benchmarks.suite.scores import competence_table

    rows, trials = synthetic()
    trials["t-skip"] = {"trial": "t-skip", "experiment": E, "algo": "skipper", "seed": 0,
                        "status": "skipped"}  # fmt: skip
    suite = load_suite(TINY_V1)
    board = build(competence_table(rows, trials, suite), trials, suite, reps=50)
    aggregate(board)
    assert _no_bar(board, "never", geometry=True) == "not ranked (too few runs)"
    assert _no_bar(board, "skipper", geometry=True) == "not run (skipped everywhere)"


def test_ranked_on_names_each_domain_so_rows_over_different_worlds_show():
    from smembed.benchmarks.suite.leaderboard import Board, Cell, ranked_on

    experiments = ["grid/a", "grid/b", "maze/c", "eye/d"]
    cells = {
        ("dqn", "grid/a"): Cell(n=5, k=5),
        ("dqn", "grid/b"): Cell(n=5, k=4),  # ran, too few competent runs
        ("sac", "maze/c"): Cell(n=5, k=5),
        ("sac", "eye/d"): Cell(n=5, k=0),
        ("dqn", "eye/d"): Cell(n=0, k=0),  # skipped there: not counted
    }
    board = Board(None, [], experiments, ["dqn", "sac", "td3"], cells, {}, {}, {}, 1)
    assert ranked_on(board, "dqn") == "grid 1 of 2"
    assert ranked_on(board, "sac", "/") == "maze 1/1, eye 0/1"
    assert ranked_on(board, "td3") == "-"  # ran nowhere
    assert ranked_on(board, "sac", "/", short=True) == "maze 1/1"  # where it is ranked
    assert ranked_on(board, "dqn", short=True) == "grid 1 of 2"


def test_the_competence_headline_compares_only_learners_ranked_on_the_same_worlds(tmp_path):
    """Issue 30: v2's headline put QR-DQN (ranked on 3 grids) first over learners ranked on 5."""
    import re
    import shutil

    from smembed.benchmarks.suite.report import write_report

    src = Path(__file__).resolve().parents[3] / "results" / "suite-v2"
    shutil.copytree(src, tmp_path / "v2")
    write_report(tmp_path / "v2", reps=200)
    here = next(
        line for line in (tmp_path / "v2" / "summary.md").read_text().splitlines()
        if line.startswith("**Here:**")
    )  # fmt: skip
    best = re.search(r"largest set of experiments \((\d+), .*?\): (\w+),", here)
    # the peers are ranked on the grids and the UMaze (6); QR-DQN on 3 grids is not among them
    assert best and int(best.group(1)) == 6 and best.group(2) != "qrdqn"
    assert "compared in the pairs only: " in here and "qrdqn" in here.split("pairs only: ")[1]


def test_the_readme_run_line_names_a_suite_that_is_no_longer_the_default(monkeypatch):
    """A run of the then default suite keeps a command that runs it once a newer one ships."""
    from smembed.benchmarks.suite import folder, formatting, results
    from smembed.benchmarks.suite.definition import DEFAULT_SUITE

    trials = {"t": {"seed": "0", "status": "done"}}
    monkeypatch.setattr(results, "read_trials", lambda f: trials)
    for tag, command, shown in [
        ("geometry-v3", "smembed suite run -o results/suite-v3",
         "smembed suite run --suite geometry-v3 -o results/suite-v3"),
        (DEFAULT_SUITE.stem, "smembed suite run -o out", "smembed suite run -o out"),
        ("geometry-v3", "smembed suite run --suite mine.yml -o out",
         "smembed suite run --suite mine.yml -o out"),
    ]:  # fmt: skip
        info = {"suite": tag, "command": command}
        monkeypatch.setattr(folder, "read_info", lambda f, info=info: info)
        assert formatting.readme_run("anywhere")[1].endswith(f": `{shown}`")
