"""The report of a levels-format folder (geometry-v3) on synthetic learners whose truth is known.

The runs are made as in ``test_reading_levels.py`` (rows a levels trial writes, no training), on
four experiments of three domains:

- ``fast`` and ``slow`` run everywhere with one geometry-quality curve, except that ``slow``'s is
  higher by :data:`LIFT` on the grids and lower by it on the eye (a learner that wins on one
  domain and loses on another);
- ``late`` runs on ``grid/a`` only, with the highest geometry of all: ranked on one experiment,
  it must not be put above the learners ranked on four;
- on ``maze/a`` a pose echo embeds the world better than the oracle: the experiment cannot
  credit knowledge and gets no verdict.
"""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from smembed.benchmarks.suite.definition import ECHO
from smembed.benchmarks.suite.leaderboard.verdicts import NOT_JUDGED, cannot_credit
from smembed.benchmarks.suite.report import write_report
from tests.benchmarks.suite.test_reading_levels import (
    BAND_SD,
    E_RANDOM,
    FRESH_SD,
    LEVELS,
    RUN_SD,
    SNAPSHOT_SD,
    N,
    _curve,
    _rows,
    geometry,
)

EXPERIMENTS = ("grid/a", "grid/b", "eye/a", "maze/a")
LIFT = 0.2
SEEDS = 5
#: the oracle's error (geometry 1 - 0.05 / 0.9 = 0.944) and the echo's on the maze (0.978)
ORACLE_ERROR, ECHO_ERROR = 0.05, 0.02
#: the echo's error on the other experiments (geometry 1 - 0.8 / 0.9 = 0.11)
ECHO_ELSEWHERE = 0.8


def suite_dict():
    # The report reads its learners from the rows (fast, slow, late); the suite's algorithms
    # are only checked by name (plan.check_names), so they name registry algorithms.
    exp = {"env": "GridWorld-v0", "quality": "optimality", "budget": {"default": 100}}
    return {"name": "synthetic-levels", "version": 3, "seeds": SEEDS,
            "algorithms": ["ppo", "a2c", "dqn"], "measures": ["graded_error"],
            "band": {"policies": 4}, "reading": {"levels": LEVELS, "primary": "competence"},
            "margin": {"floor": 0.01, "fresh_starts": 3},
            "experiments": {e: dict(exp, competence=0.9) for e in EXPERIMENTS}}  # fmt: skip


def _reference_runs(rng, exp, seed):
    base = {"experiment": exp, "seed": seed, "budget": 100, "checkpoint": 0, "timesteps": 0,
            "embedded": 1, "eval_time": 0.1}  # fmt: skip
    # the random walk's quality differs by seed (0.05, 0.06, ...): the references table averages
    # every seed's
    runs = {"random": [dict(base, algo="random", optimality=0.05 + 0.01 * seed,
                            graded_error=E_RANDOM)]}  # fmt: skip
    oracle = dict(base, algo="oracle", optimality=1.0, graded_error=ORACLE_ERROR)
    runs["oracle"] = [oracle] + [
        dict(oracle, draw=k, graded_error=ORACLE_ERROR + rng.normal(0, FRESH_SD))
        for k in range(1, 4)
    ]
    runs["optimal"] = [
        dict(base, algo="optimal", optimality=1.0, draw=k,
             graded_error=0.06 + rng.normal(0, BAND_SD / 5))
        for k in range(4)
    ]  # fmt: skip
    # the pose echo runs everywhere (one row a seed, as main's trial writes it); only on the
    # maze does it embed the world as well as the oracle
    echo = ECHO_ERROR if exp.startswith("maze/") else ECHO_ELSEWHERE
    runs[ECHO] = [dict(base, algo=ECHO, optimality=0.1, graded_error=echo)]
    return runs


def _learners(exp):
    """(algo, midpoint, snapshot block, lift) of the learners that run on ``exp``."""
    slow = LIFT if exp.startswith("grid/") else -LIFT if exp.startswith("eye/") else 0.0
    out = [("fast", 0.35, 1, 0.0), ("slow", 0.65, 8, slow)]
    if exp == "grid/a":
        out.append(("late", 0.5, 2, 0.3))
    return out


def synthetic_run(rng):
    """Rows and trials of the run (module docstring)."""
    results, trials = [], {}
    for exp in EXPERIMENTS:
        for seed in range(SEEDS):
            runs = _reference_runs(rng, exp, seed)
            for algo, midpoint, block, lift in _learners(exp):
                q = _curve(rng, midpoint + rng.normal(0, 0.03), block)
                noise = rng.normal(0, RUN_SD) + rng.normal(0, SNAPSHOT_SD, N)
                g = np.clip(geometry(q) + lift + noise, 0, 1)
                rows = _rows(f"{exp}|{algo}|{seed}", algo, exp, seed, q, g)
                runs[algo] = [dict(r, eval_time=0.1 if r["embedded"] else 0.01) for r in rows]
            for algo, rows in runs.items():
                tid = f"{exp}|{algo}|{seed}"
                results += [dict(r, trial=tid) for r in rows]
                trials[tid] = {"trial": tid, "experiment": exp, "algo": algo, "seed": seed,
                               "status": "done", "wall_time": 2.0,
                               "eval_time": sum(r["eval_time"] for r in rows)}  # fmt: skip
    return results, trials


def write_run(folder: Path, results, trials, suite=None):
    """A run folder as ``smembed suite run`` leaves it (text cells, checksums)."""
    from smembed.benchmarks.suite.integrity import checksum
    from smembed.benchmarks.suite.runner import write_trials

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "suite.yml").write_text(yaml.safe_dump(suite or suite_dict(), sort_keys=False))
    columns = list(dict.fromkeys(k for r in results for k in r))
    text = [{k: "" if r.get(k) is None else str(r.get(k, "")) for k in columns} for r in results]
    with open(folder / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        w.writerows(text)
    recorded = {}
    for tid, t in trials.items():
        mine = [r for r in text if r["trial"] == tid]
        recorded[tid] = {**t, "n_rows": len(mine), "checksum": checksum(mine)}
    write_trials(folder, recorded)
    info = {"suite": "synthetic-levels-v3", "planned": len(trials), "command": "made up"}
    (folder / "run.json").write_text(json.dumps(info))
    return folder


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("v3") / "run"
    write_run(folder, *synthetic_run(np.random.default_rng(3)))
    paths = write_report(folder, reps=300)
    return folder, paths


def _table(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _rows_of(markdown):
    lines = [ln for ln in markdown.splitlines() if ln.startswith("| ")]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in lines]


def test_a_null_at_or_above_the_oracle_or_inside_the_band_cannot_credit_knowledge():
    oracle, band = [0.90, 0.92, 0.91], [0.85, 0.88, 0.9, 0.93]
    assert cannot_credit({"untrained ppo": [0.1, 0.2, 0.15]}, oracle, band) is None
    flag = cannot_credit({"untrained ppo": [0.1, 0.2], "echo": [0.95, 0.96, 0.94]}, oracle, band)
    assert flag is not None and flag["null"] == "echo" and flag["geometry"] == pytest.approx(0.95)
    # inside the band (above its 5 % end) but below the oracle: flagged too
    inside = cannot_credit({"echo": [0.87, 0.87]}, oracle, band)
    assert inside is not None and inside["threshold"] == pytest.approx(np.percentile(band, 5))
    # no band: the oracle alone decides; no finite null: nothing to flag
    assert cannot_credit({"echo": [0.87]}, oracle) is None
    assert cannot_credit({"echo": [math.nan]}, oracle, band) is None


def test_the_levels_report_writes_every_file(report):
    folder, paths = report
    names = {p.name for p in paths}
    assert names >= {"scores.csv", "pairs.csv", "reread.csv", "leaderboard.md",
                     "leaderboard-readme.md", "experiments.md", "diagnostics.md", "summary.md",
                     "profiles.png", "iqm.png", "poi.png", "curves.png", "heatmap.png",
                     "steps.png"}  # fmt: skip
    scores = _table(folder / "scores.csv")
    # one row per run (a band draw and a fresh-start draw are runs), every read's column
    # (random, oracle and its 3 fresh draws, 4 band draws, the echo, fast, slow; late on one)
    assert len(scores) == len(EXPERIMENTS) * SEEDS * (1 + 4 + 4 + 1 + 2) + SEEDS
    assert {"reached_competence", "q_lo_full_half", "direct_graded_error_below",
            "start_score_graded_error"} <= set(scores[0])  # fmt: skip
    pairs = _table(folder / "pairs.csv")
    assert {
        "margin",
        "margin_by",
        "primary_verdict",
        "verdict",
        "reversed_at",
        "difference_below",
        "difference_full",
        "difference_low",
    } <= set(pairs[0])
    reread = _table(folder / "reread.csv")
    assert {"verdict", "verdict_half", "reversed"} <= set(reread[0])
    diagnostics = (folder / "diagnostics.md").read_text()
    assert (
        "Spearman (q_hi - level, read) pooled" in diagnostics and "measurement share" in diagnostics
    )


def test_the_reading_diagnostics_give_spearman_per_domain_from_the_reads(report):
    """The per-domain rho is the learners' reads' own, domain by domain (not the pooled one)."""
    from scipy.stats import spearmanr

    folder, _ = report
    table = (folder / "diagnostics.md").read_text().split("\n\n")[2]
    rows = _rows_of(table)
    header, competence = rows[0], next(r for r in rows if r[0] == "competence")
    cell = competence[header.index("pooled per domain")]
    shown = dict(part.split(" ") for part in cell.split(", "))
    assert list(shown) == ["grid", "eye", "maze"]
    learners = ("fast", "slow", "late")
    runs = [s for s in _table(folder / "scores.csv")
            if s["algo"] in learners and s["reached_competence"] == "True"]  # fmt: skip
    for dom, text in shown.items():
        mine = [s for s in runs if s["experiment"].startswith(dom + "/")]
        over = [float(s["q_hi_competence"]) - 0.9 for s in mine]
        read = [float(s["score_graded_error_competence"]) for s in mine]
        assert float(text) == pytest.approx(spearmanr(over, read).statistic, abs=0.006), dom


def test_a_learner_ranked_on_fewer_experiments_is_not_put_above(report):
    folder, _ = report
    board = _rows_of((folder / "leaderboard.md").read_text().split("\n\n")[0])
    names = [r[0].split(" ")[0] for r in board[1:]]
    assert names.index("late") > max(names.index("fast"), names.index("slow"))
    groups = {r[0].split(" ")[0]: r[1] for r in board[1:]}
    assert groups["late"] != groups["fast"] == groups["slow"]
    # late has the highest IQM of all: still, no headline puts it first by that IQM
    summary = (folder / "summary.md").read_text()
    here = next(ln for ln in summary.splitlines() if ln.startswith("**Here:**"))
    assert "on the experiments each pair shares" in here and not here.startswith("**Here:** Late")
    assert "Highest IQM" not in summary


def test_the_headline_is_drawn_from_the_shared_pairs(report):
    folder, _ = report
    pairs = [p for p in _table(folder / "pairs.csv") if p["scope"] == "all"]
    here = next(ln for ln in (folder / "summary.md").read_text().splitlines()
                if ln.startswith("**Here:**"))  # fmt: skip
    for p in pairs:
        if p["verdict"] in ("X knows more", "Y knows more"):
            a, b = (p["x"], p["y"]) if p["verdict"] == "X knows more" else (p["y"], p["x"])
            assert f"{a} knows more geometry than" in here and b in here
    # the pooled pairs leave the flagged maze out
    assert all("maze/a" not in p["experiments_judged"] for p in pairs)


def test_a_flagged_experiment_gets_no_verdict(report):
    folder, _ = report
    maze = [p for p in _table(folder / "pairs.csv") if p["scope"] == "maze"]
    assert maze and all(p["verdict"] == NOT_JUDGED for p in maze)
    summary = (folder / "summary.md").read_text()
    assert "maze/a cannot credit knowledge: echo has geometry 0.978" in summary
    maze_line = next(ln for ln in summary.splitlines() if ln.startswith("- **In the mazes**"))
    assert "knows more" not in maze_line and "not judged" in maze_line
    assert "maze/a cannot credit knowledge" in (folder / "experiments.md").read_text()


def test_a_learner_that_wins_on_one_domain_and_loses_on_another_is_said(report):
    folder, _ = report
    pairs = {p["scope"]: p for p in _table(folder / "pairs.csv")
             if {p["x"], p["y"]} == {"fast", "slow"}}  # fmt: skip

    def winner(p):
        return p["x"] if p["verdict"] == "X knows more" else p["y"]

    assert "knows more" in pairs["grid"]["verdict"] and winner(pairs["grid"]) == "slow"
    assert "knows more" in pairs["eye"]["verdict"] and winner(pairs["eye"]) == "fast"
    summary = (folder / "summary.md").read_text()
    assert "Not the same answer on every domain" in summary and "depends on the world" in summary


def test_the_readme_leaderboard_block_reads_a_levels_folder(report, tmp_path):
    from smembed.benchmarks.cli.readme import leaderboard_block, leaderboard_page

    folder, _ = report
    results = tmp_path / "results"
    results.mkdir()
    (results / "suite-v3").symlink_to(folder, target_is_directory=True)
    (results / "suite-v2").mkdir()  # an older run with a report: the newest is the README's
    (results / "suite-v2" / "leaderboard.md").write_text("| learner |\n|---|\n| old |\n")
    block = leaderboard_block(results, tmp_path)
    assert "(`graded_error`; 0 = random walk" in block and "| late |" in block
    assert "| old |" not in block
    assert "results/suite-v3/summary.md" in block
    page = leaderboard_page(results, tmp_path / "docs" / "leaderboard.md")
    assert "![poi](../results/suite-v3/poi.png)" in page and "### grid/a" in page
    assert "Diagnostics of the reading" in page


def test_the_pose_echo_is_a_null_model_never_a_learner(report, tmp_path):
    folder, _ = report
    scores = [s for s in _table(folder / "scores.csv") if s["algo"] == ECHO]
    assert len(scores) == len(EXPERIMENTS) * SEEDS  # read, as a reference, on every experiment
    board = _rows_of((folder / "leaderboard.md").read_text().split("\n\n")[0])
    assert ECHO not in {r[0].split(" ")[0] for r in board[1:]}
    assert ECHO not in {x for p in _table(folder / "pairs.csv") for x in (p["x"], p["y"])}
    readme = (folder / "leaderboard-readme.md").read_text()
    assert f"| {ECHO} |" not in readme
    # a null model in the references' table; weak elsewhere, it flags the maze only
    assert f"| {ECHO} | 0." in (folder / "leaderboard.md").read_text()
    summary = (folder / "summary.md").read_text()
    assert summary.count("cannot credit knowledge: echo") == summary.count("maze/a cannot credit")


def test_a_learner_skipped_everywhere_is_named_not_ranked(tmp_path):
    results, trials = synthetic_run(np.random.default_rng(3))
    for e in EXPERIMENTS:
        trials[f"{e}|idle|0"] = {"trial": f"{e}|idle|0", "experiment": e, "algo": "idle",
                                 "seed": 0, "status": "skipped"}  # fmt: skip
    folder = write_run(tmp_path / "run", results, trials)
    write_report(folder, reps=100)
    assert "| idle (not run: no done trial) |" in (folder / "leaderboard.md").read_text()
    readme = (folder / "leaderboard-readme.md").read_text()
    assert "| idle |" not in readme and "Skipped on every experiment: idle." in readme


def test_the_references_quality_is_every_seeds_and_the_oracles_on_its_own_starts(report):
    """A reference's quality in experiments.md is the mean over its runs of every seed (the
    random walk's 0.05..0.09: mean 0.070, sample SD 0.016), and the oracle's excludes its
    fresh-start draws."""
    folder, _ = report
    text = (folder / "experiments.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| random |")]
    assert rows and all(line.split("|")[3].strip() == "0.070 ± 0.016" for line in rows)
    oracle = [line for line in text.splitlines() if line.startswith("| oracle |")]
    assert oracle and all(line.split("|")[3].strip() == "1.000 ± 0.000" for line in oracle)


def test_the_spacing_check_withholds_what_the_re_read_does_not_confirm(report, tmp_path):
    """v4's reading.spacing_check on the same rows: only verdicts the re-read gives are printed."""
    from smembed.benchmarks.suite.reading import SPACING

    folder, _ = report
    assert "has no spacing check" in (folder / "diagnostics.md").read_text()
    plain = {(r["scope"], r["x"], r["y"]): r for r in _table(folder / "reread.csv")}
    assert all(r["verdict"] == r["verdict_all"] for r in plain.values())
    checked = suite_dict()
    checked["reading"]["spacing_check"] = True
    rng = np.random.default_rng(3)
    write_run(tmp_path / "v4", *synthetic_run(rng), suite=checked)
    write_report(tmp_path / "v4", reps=300)
    rows = _table(tmp_path / "v4" / "reread.csv")
    assert {(r["scope"], r["x"], r["y"]) for r in rows} == set(plain)
    for r in rows:
        same = r["verdict_all"] == plain[(r["scope"], r["x"], r["y"])]["verdict"]
        assert same, r  # the check changes no read, only what is printed
        knows = r["verdict_all"] in ("X knows more", "Y knows more")
        if knows and r["verdict_half"] != r["verdict_all"]:
            assert r["verdict"] == SPACING and r["withheld"] == "True", r
        else:
            assert r["verdict"] == r["verdict_all"] and r["withheld"] == "False", r
    diagnostics = (tmp_path / "v4" / "diagnostics.md").read_text()
    withheld = sum(r["withheld"] == "True" for r in rows if r["scope"] == "all")
    assert f"it withheld {withheld} verdict(s)" in diagnostics
    assert "*Spacing check:* Declared on 2026-12-24" in (tmp_path / "v4" / "summary.md").read_text()


def test_the_landing_check_withholds_only_what_its_reads_landing_could_have_made(report, tmp_path):
    """reading.landing_check on the same rows: a verdict of knowing more stands only where it
    clears the margin after what the pair's landing difference could add (LANDING_CHECK)."""
    from smembed.benchmarks.suite.reading import LANDING

    folder, _ = report
    plain = {(r["scope"], r["x"], r["y"]): r for r in _table(folder / "pairs.csv")}
    assert "has no landing check" in (folder / "diagnostics.md").read_text()
    assert "landing" not in next(iter(plain.values()))
    checked = suite_dict()
    checked["reading"]["landing_check"] = True
    write_run(tmp_path / "v5", *synthetic_run(np.random.default_rng(3)), suite=checked)
    write_report(tmp_path / "v5", reps=300)
    rows = _table(tmp_path / "v5" / "pairs.csv")
    assert {(r["scope"], r["x"], r["y"]) for r in rows} == set(plain)
    held = 0
    for r in rows:
        assert r["verdict_before_landing"] == plain[(r["scope"], r["x"], r["y"])]["verdict"], r
        if r["verdict"] == LANDING:
            held += 1
            lost = float(r["difference_low"]) - float(r["landing_added_high"])
            won = float(r["difference_high"]) - float(r["landing_added_low"])
            assert lost < float(r["margin"]) or won > -float(r["margin"]), r
        elif r["verdict"] == "X knows more" and r["landing"] != "unchecked":
            lost = float(r["difference_low"]) - float(r["landing_added_high"])
            assert lost >= float(r["margin"]), r
    diagnostics = (tmp_path / "v5" / "diagnostics.md").read_text()
    assert f"Over every scope it withheld {held} of" in diagnostics
    unchecked = sum(r["landing"] == "unchecked" for r in rows)
    assert f"; {unchecked} could not be checked" in diagnostics
    assert "*Landing check:* Declared on 2026-12-24" in diagnostics


def test_the_leaderboard_iqms_leave_out_what_cannot_credit_knowledge(report):
    """maze/a (the echo beats the oracle) is in no IQM a leaderboard row shows or is ordered by."""
    from scipy.stats import trim_mean

    folder, _ = report
    reads = [r for r in _table(folder / "scores.csv")
             if r["algo"] == "fast" and r["reached_competence"] == "True"]  # fmt: skip
    credited = [float(r["score_graded_error_competence"]) for r in reads
                if r["experiment"] != "maze/a"]  # fmt: skip
    everywhere = [float(r["score_graded_error_competence"]) for r in reads]
    assert abs(trim_mean(credited, 0.25) - trim_mean(everywhere, 0.25)) > 0.002  # it matters
    compact = (folder / "leaderboard-readme.md").read_text()
    (row,) = [r for r in _rows_of(compact) if r[0] == "fast"]
    assert float(row[1].split()[0]) == pytest.approx(trim_mean(credited, 0.25), abs=6e-4)
    assert "maze" not in row[3] and "Left out (cannot credit knowledge): maze/a." in compact
    board = (folder / "leaderboard.md").read_text()
    assert all("maze" not in r[8] for r in _rows_of(board)[2:] if r[0] in ("fast", "slow"))
    assert "left out of every IQM here" in board
