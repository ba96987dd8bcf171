"""The suite without Ray: the definition, bad input, scores and rliable's estimators."""

import json
import re
import socket
from pathlib import Path

import numpy as np
import pytest

from smembed.benchmarks.cli import main
from smembed.benchmarks.suite import stats
from smembed.benchmarks.suite.definition import SuiteError, load_suite, parse_suite
from smembed.benchmarks.suite.scores import score_table, trial_scores

TINY = Path(__file__).with_name("tiny.yml")
Q = "optimality"


V0 = Path(__file__).parents[3] / "benchmarks" / "suite" / "geometry-v0.yml"


def test_the_default_suite_is_the_newest_shipped():
    from smembed.benchmarks.suite.definition import DEFAULT_SUITE

    shipped = sorted(DEFAULT_SUITE.parent.glob("geometry-v*.yml"))
    assert V0.resolve() in [p.resolve() for p in shipped]  # smembed/ links to benchmarks/
    assert load_suite().version == max(load_suite(p).version for p in shipped)


def test_shipped_suite_covers_both_envs_and_both_action_kinds():
    suite = load_suite(V0)
    assert suite.tag == "geometry-v0"
    ids = set(suite.experiments)
    assert {"grid/open", "grid/four-rooms", "grid/barrier", "grid/u-maze", "grid/open-8"} <= ids
    assert {"eye/china-16", "eye/china-continuous", "eye/ballistic"} <= ids
    envs = {e.env for e in suite.experiments.values()}
    assert {"GridWorld-v0", "RovingEye-v0", "RovingEyeBallistic-v0"} <= envs
    kinds = {e.env_kwargs.get("action_type", "discrete") for e in suite.experiments.values()}
    assert {"discrete", "discrete16", "continuous"} <= kinds
    assert suite.budget("grid/open", "dqn") == suite.experiments["grid/open"].budget["value"]
    assert (
        suite.budget("grid/open", "ppo", 0.5)
        == suite.experiments["grid/open"].budget["policy"] // 2
    )


def test_suite_list_prints_every_experiment(capsys):
    assert main(["suite", "list"]) == 0
    out = capsys.readouterr().out
    suite = load_suite()
    assert suite.tag in out and all(e in out for e in suite.experiments)


@pytest.mark.parametrize(
    ("patch", "match"),
    [
        ({"experiment": {}}, r"unknown key 'experiment'.*Did you mean 'experiments'"),
        (
            {"experiments": {"a": {"env": "GridWorld-v0", "budget": {"x": 1}, "seeds": 2}}},
            r"experiments\['a'\] has an unknown key 'seeds'",
        ),
        (
            {"experiments": {"a": {"env": "GridWorld-v0", "budget": {"nope": 1}, "quality": Q}}},
            r"budget has an unknown key 'nope'",
        ),
        (
            {"experiments": {"a": {"env": "GridWorld-v0", "budget": {"x": 1}}}},
            r"experiments\['a'\] needs the key 'quality'",
        ),
        (
            {"experiments": {"a": {"env": "GridWorld-v0", "budget": {}, "quality": "fun"}}},
            r"quality must be one of",
        ),
        ({"quick": {"sedes": 1}}, r"quick has an unknown key 'sedes'"),
    ],
    ids=["top", "experiment", "family", "no-quality", "quality", "quick"],
)
def test_bad_suite_keys_are_rejected_by_name(patch, match):
    raw = {
        "name": "t",
        "version": 0,
        "families": {"x": ["ppo"]},
        "experiments": {"a": {"env": "GridWorld-v0", "budget": {"x": 10}, "quality": Q}},
    }
    raw.update(patch)
    with pytest.raises(SuiteError, match=match):
        parse_suite(raw, "t.yml")


def test_x_keys_hold_anchors():
    raw = {
        "name": "t",
        "version": 0,
        "x-common": {"a": 1},
        "experiments": {"a": {"env": "GridWorld-v0", "budget": {"default": 10}, "quality": Q}},
    }
    assert parse_suite(raw).budget("a", "ppo") == 10


def _closed_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _fails(argv, match, capsys):
    """``smembed <argv>`` exits 2 with one line naming the problem."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("smembed: error: suite ") and err.count("\n") == 1, err
    assert re.search(match, err), err


@pytest.mark.parametrize(
    ("flags", "match"),
    [
        (["--experiments", "grid/nope"], r"--experiments must name experiments of tiny-v1"),
        (["--algos", "ppoo"], r"--algos: algo must be one of .*Did you mean 'ppo'"),
        (["--algos", "random"], r"--algos: 'random' is a reference"),
        (["--seeds", "0"], r"--seeds must be an int >= 1; got 0"),
        (["--max-concurrent", "0"], r"--max-concurrent must be an int >= 1"),
        (["--retries", "-1"], r"--retries must be an int >= 0; got -1"),
        (["--storage", "nope://bucket/run"], r"--storage must be a path or a filesystem URI"),
        (["--address", f"127.0.0.1:{_closed_port()}"], r"--address '127.0.0.1:\d+' is unreachable"),
    ],
    ids=[
        "experiment",
        "algo",
        "reference",
        "seeds",
        "concurrency",
        "retries",
        "storage",
        "address",
    ],
)
def test_bad_run_flags_fail_before_anything_runs(tmp_path, flags, match, capsys):
    out = tmp_path / "out"
    _fails(["suite", "run", "--suite", str(TINY), "-o", str(out), *flags], match, capsys)
    assert not out.exists()


def test_bad_suite_file_names_the_flag(tmp_path, capsys):
    bad = tmp_path / "bad.yml"
    bad.write_text(TINY.read_text().replace("checkpoints:", "checkponts:"))
    argv = ["suite", "run", "--suite", str(bad), "-o", str(tmp_path / "out")]
    _fails(argv, r"--suite .*unknown key 'checkponts'", capsys)
    missing = ["suite", "list", "--suite", str(tmp_path / "missing.yml")]
    _fails(missing, r"--suite must be a suite YAML file", capsys)


@pytest.mark.parametrize(
    ("old", "new", "flags", "match"),
    [
        (
            "[lspi, a2c]",
            "[lspi, ppoo]",
            [],
            r"--suite \S*bad.yml: algorithms: .*Did you mean 'ppo'",
        ),
        ("seeds: 1,", "seeds: 1, algorithms: [lspi, ppoo],", ["--quick"], r": quick.algorithms: "),
        ("[lspi, a2c]", "[lspi, random]", [], r": algorithms: 'random' is a reference"),
    ],
    ids=["algorithms", "quick.algorithms", "reference"],
)
def test_an_unknown_algorithm_of_a_suite_file_names_the_file_and_its_key(
    tmp_path, old, new, flags, match, capsys
):
    bad = tmp_path / "bad.yml"
    assert old in TINY.read_text()
    bad.write_text(TINY.read_text().replace(old, new))
    out = tmp_path / "out"
    assert main(["suite", "run", "--suite", str(bad), "-o", str(out), *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith("smembed: error: suite run: --suite ") and err.count("\n") == 1, err
    assert re.search(match, err) and "--algos" not in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        (
            "max_episode_steps: 30\n    starts: all",
            "max_episode_steps: 30\n      obstacle_density: 2\n    starts: all",
            r"experiments.grid/corridor cannot make GridWorld-v0 here \(.*obstacle_density",
        ),
        (
            'env: GridWorld-v0\n    env_kwargs:\n      layout: ["G',
            'env: NeedsAnExtra-v0\n    env_kwargs:\n      layout: ["G',
            r"cannot make NeedsAnExtra-v0 here \(need the foo "
            r"extra: pip install foo\); install what it names, or leave the experiment out",
        ),
    ],
    ids=["env_kwargs", "missing-extra"],
)
def test_an_env_the_run_cannot_make_fails_before_anything_runs(
    tmp_path, old, new, match, capsys, monkeypatch
):
    import gymnasium as gym

    def needs_an_extra(**kwargs):
        raise ImportError("need the foo extra: pip install foo")

    monkeypatch.setitem(
        gym.registry,
        "NeedsAnExtra-v0",
        gym.envs.registration.EnvSpec("NeedsAnExtra-v0", needs_an_extra),
    )
    bad = tmp_path / "bad.yml"
    assert old in TINY.read_text()
    bad.write_text(TINY.read_text().replace(old, new, 1))
    out = tmp_path / "out"
    _fails(["suite", "run", "--suite", str(bad), "-o", str(out)], match, capsys)
    assert not out.exists()


def test_folder_of_another_suite_version_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "run.json").write_text(json.dumps({"suite": "tiny-v0"}))
    (out / "results.csv").write_text("trial\nx\n")
    argv = ["suite", "run", "--suite", str(TINY), "-o", str(out)]
    _fails([*argv, "--resume"], r"-o .* holds results of suite 'tiny-v0', not 'tiny-v1'", capsys)
    (out / "run.json").write_text(json.dumps({"suite": "tiny-v1"}))
    _fails(argv, r"pass --resume to finish it", capsys)
    assert (out / "results.csv").read_text() == "trial\nx\n"  # nothing of the user's was touched


# -- scores --------------------------------------------------------------------------------------
def _rows(algo, seed, errors, quality, experiment="grid/corridor"):
    return [
        {
            "trial": f"{experiment}|{algo}|{seed}",
            "experiment": experiment,
            "algo": algo,
            "seed": str(seed),
            "checkpoint": str(i),
            "timesteps": str(100 * i),
            "procrustes_error": str(e),
            "optimality": str(q),
            "success_rate": "1",
            "mean_score": "",
        }
        for i, (e, q) in enumerate(zip(errors, quality, strict=True))
    ]


def test_trial_scores_auc_and_spearman():
    s = trial_scores(
        _rows("a", 0, [0.9, 0.5, 0.1], [0.0, 0.5, 1.0]), "optimality", ["procrustes_error"]
    )
    assert s["final_procrustes_error"] == pytest.approx(0.1)
    # trapezoid over progress 0, .5, 1: (0.9 + 0.5) / 4 + (0.5 + 0.1) / 4
    assert s["auc_procrustes_error"] == pytest.approx(0.5)
    assert s["spearman_procrustes_error"] == pytest.approx(-1.0)
    assert s["quality"] == 1.0


def test_geometry_score_is_normalised_per_seed_on_the_references():
    suite = load_suite(TINY)
    rows, trials = [], {}
    for algo, seed, err in [
        ("random", 0, 0.9),
        ("oracle", 0, 0.1),
        ("lspi", 0, 0.5),
        ("random", 1, 0.8),
        ("oracle", 1, 0.2),
        ("lspi", 1, 0.2),
        ("a2c", 1, 0.95),
    ]:
        r = _rows(algo, seed, [err], [0.5])
        rows += r
        trials[r[0]["trial"]] = {"status": "done"}
    trials["grid/corridor|a2c|1"] = {"status": "failed"}
    got = {(s["algo"], s["seed"]): s["geometry_score"] for s in score_table(rows, trials, suite)}
    assert got[("lspi", 0)] == pytest.approx(0.5)
    assert got[("lspi", 1)] == pytest.approx(1.0)
    assert got[("random", 1)] == pytest.approx(0.0) and got[("oracle", 0)] == pytest.approx(1.0)
    assert ("a2c", 1) not in got  # failed trials are not scored


# -- rliable's estimators ------------------------------------------------------------------------
def test_iqm_is_the_mean_of_the_middle_half():
    assert stats.iqm(np.arange(8.0)) == pytest.approx(3.5)
    x = np.random.default_rng(0).normal(size=400)
    mid = np.sort(x)[100:300]
    assert stats.iqm(x) == pytest.approx(mid.mean())


def test_bootstrap_is_stratified_by_task():
    # each task always contributes all its runs, so resamples of two constant tasks never
    # change the IQM; an unstratified bootstrap would
    tasks = [np.zeros(4), np.ones(4)]
    assert stats.iqm_interval(tasks, reps=300) == (0.5, 0.5, 0.5)
    p, lo, hi = stats.iqm_interval([np.arange(6.0), np.arange(6.0) + 10], reps=500)
    assert lo < p < hi


def test_probability_of_improvement():
    rng = np.random.default_rng(1)
    a = [rng.random(5) for _ in range(3)]
    assert stats.probability_of_improvement([x + 2 for x in a], a, reps=200)[:1] == (1.0,)
    p, lo, hi = stats.probability_of_improvement(a, a, reps=400)
    assert p == pytest.approx(0.5) and lo < 0.5 < hi
    # Mann-Whitney with ties: P(x > y) + P(x = y) / 2
    assert stats.probability_of_improvement([[1.0, 2.0]], [[1.0, 0.0]], reps=0)[0] == 0.875


def test_performance_profile_weighs_tasks_equally():
    prof, lo, hi = stats.performance_profile([[0.0, 1.0], [1.0, 1.0, 1.0, 1.0]], [0.5], reps=200)
    assert prof[0] == pytest.approx(0.75)  # (1/2 + 4/4) / 2, not 5/6 pooled
    assert lo[0] <= prof[0] <= hi[0]


def test_readme_leaderboard_section_is_generated(tmp_path):
    from smembed.benchmarks.cli.readme import leaderboard_block

    folder = tmp_path / "suite"
    folder.mkdir()
    assert leaderboard_block(tmp_path) == ""
    (folder / "leaderboard.md").write_text("| algorithm |\n|---|\n| ppo |\n")
    (folder / "run.json").write_text(
        json.dumps(
            {
                "suite": "tiny-v1",
                "command": "smembed x",
                "wall_time": 120.0,
                "machine": "2 CPU cores",
            }
        )
    )
    (folder / "trials.csv").write_text("trial,seed,status\na,0,done\nb,2,done\n")
    text = leaderboard_block(tmp_path)
    assert text.startswith("## Leaderboard") and "| ppo |" in text
    assert "`tiny-v1`, seeds 0..2, 2 min on 2 CPU cores: `smembed x`" in text
    # linked from where the README is, wherever the results folder was found
    linked = leaderboard_block(tmp_path, relative_to=tmp_path.parent)
    assert f"]({tmp_path.name}/suite/summary.md)." in linked


@pytest.mark.parametrize("algo", ["lspi", "dqn"])
def test_a_learner_that_cannot_act_in_the_env_is_skipped_with_the_reason(algo):
    """LSPI (a TypeError) and DQN (SB3's check) on the ballistic eye's Box actions: skipped."""
    from smembed.benchmarks.suite.trial import TrialSpec, run_trial

    exp = load_suite(V0).experiments["eye/ballistic"]
    rows = []
    result = run_trial(TrialSpec(exp, algo, 0, budget=64, checkpoints=1), rows.append)
    assert result["status"] == "skipped" and rows == []
    assert "action space" in result["reason"] and "Box" in result["reason"]


@pytest.mark.parametrize("algo", ["oracle", "random"])
def test_the_maze_references_are_measured_on_the_trials_starts(algo):
    """PointMaze (the maze extra): the waypoint oracle reaches the goal; both on the same starts."""
    from smembed.benchmarks.suite.definition import Experiment
    from smembed.benchmarks.suite.trial import TrialSpec, run_trial

    exp = Experiment(
        id="maze/point-umaze", env="SensorimotorPointMaze-UMaze-v3", env_kwargs={}, starts=8,
        quality="success_rate", budget={},
    )  # fmt: skip
    rows = []
    result = run_trial(TrialSpec(exp, algo, 0, budget=64, checkpoints=1), rows.append)
    assert result["status"] == "done" and len(rows) == 1
    assert rows[0]["n_points"] == 8
    assert (rows[0]["success_rate"] == 1.0) is (algo == "oracle")


def test_the_maze_band_is_waypoint_draws_on_the_trials_starts():
    """PointMaze's band: one row per draw, every draw at the goal, the draws' errors apart."""
    from smembed.benchmarks.suite.definition import Experiment
    from smembed.benchmarks.suite.trial import DRAW, TrialSpec, run_trial

    exp = Experiment(
        id="maze/point-umaze", env="SensorimotorPointMaze-UMaze-v3", env_kwargs={}, starts=8,
        quality="success_rate", budget={},
    )  # fmt: skip
    rows = []
    result = run_trial(TrialSpec(exp, "optimal", 0, 1, 1, 3), rows.append)
    assert result["status"] == "done" and [r[DRAW] for r in rows] == [0, 1, 2]
    assert all(r["n_points"] == 8 and r["success_rate"] == 1.0 for r in rows)
    assert len({round(r["graded_error"], 9) for r in rows}) == 3


# -- the geometry-v1 format ----------------------------------------------------------------------
TINY_V1 = Path(__file__).with_name("tiny-v1.yml")


def _v1(**experiment):
    base = {"env": "GridWorld-v0", "budget": {"default": 10}, "quality": "optimality"}
    return {
        "name": "t",
        "version": 1,
        "algorithms": ["ppo", "dqn"],
        "families": {"policy": ["ppo", "a2c"]},
        "experiments": {"a": {**base, "competence": 0.9}, "b": {**base, **experiment}},
    }


def test_v1_keys_competence_band_and_budget_by_algorithm():
    suite = load_suite(TINY_V1)
    assert suite.competence and suite.band == 3
    assert suite.references == ("random", "oracle", "optimal")
    assert suite.experiments["grid/zigzag"].competence == 0.9
    # the algorithm's own key wins over its family's; the family's serves the others
    assert suite.budget("grid/zigzag", "a2c") == 300
    assert suite.budget("grid/zigzag", "ppo") == 800
    assert suite.budget("grid/zigzag", "lspi") == 600
    # the first format has neither: no band, no competence, the references of v0
    v0 = load_suite(TINY)
    assert not v0.competence and v0.band == 0 and v0.references == ("random", "oracle")
    assert parse_suite(_v1(competence=1, quality="normalized_score")).experiments["b"].competence


@pytest.mark.parametrize(
    ("patch", "top", "match"),
    [
        ({}, {}, r"experiments\['b'\] needs the key 'competence'.*every experiment or for none"),
        ({"competence": 1.5}, {}, r"b'\]\.competence must be a number in \(0, 1\] \(on optim"),
        ({"competence": "high"}, {}, r"competence must be a number in \(0, 1\] .*got 'high'"),
        ({"competence": 0.9}, {"band": {"policies": 1}}, r"band\.policies must be an int >= 2"),
        ({"competence": 0.9}, {"band": {"polices": 3}}, r"band has an unknown key 'polices'"),
        ({"competence": 0.9, "budget": {"dqm": 5}}, {}, r"unknown key 'dqm'.*Did you mean 'dqn'"),
    ],
    ids=["missing", "range", "type", "band-size", "band-key", "budget-key"],
)
def test_bad_v1_keys_are_rejected_by_name(patch, top, match):
    raw = _v1(**patch)
    raw.update(top)
    with pytest.raises(SuiteError, match=match):
        parse_suite(raw, "t.yml")


def test_band_needs_competence_thresholds():
    raw = {
        "name": "t",
        "version": 0,
        "band": {"policies": 4},
        "experiments": {"a": {"env": "GridWorld-v0", "budget": {"default": 10}, "quality": Q}},
    }
    with pytest.raises(SuiteError, match=r"band needs competence thresholds"):
        parse_suite(raw, "t.yml")


def test_band_trial_rows_are_optimal_draws_keyed_apart_from_checkpoints():
    from smembed.benchmarks.suite.trial import DRAW, TrialSpec, row_key, run_trial

    suite = load_suite(TINY_V1)
    exp = suite.experiments["grid/zigzag"]
    rows = []
    result = run_trial(TrialSpec(exp, "optimal", 1, 1, suite.checkpoints, 4), rows.append)
    assert result["status"] == "done" and result["n_rows"] == len(rows) == 4
    assert [r[DRAW] for r in rows] == [0, 1, 2, 3]
    assert {(r["checkpoint"], r["timesteps"]) for r in rows} == {(0, 0)}  # nothing trained
    assert len({row_key(r) for r in rows}) == 4
    assert all(r["optimality"] == 1.0 and r["success_rate"] == 1.0 for r in rows)
    # the draws break ties differently: their errors differ (this layout has ties)
    assert len({round(r["graded_error"], 9) for r in rows}) > 1
    # the same seed gives the same draws
    again = []
    run_trial(TrialSpec(exp, "optimal", 1, 1, suite.checkpoints, 2), again.append)
    assert [r["graded_error"] for r in again] == [r["graded_error"] for r in rows[:2]]
    # the plan holds one band trial per (experiment, seed), after the two references
    from smembed.benchmarks.suite.runner import RunConfig, plan

    specs = plan(RunConfig(suite=suite, seeds=1))
    assert [(s.algo, s.policies) for s in specs] == [
        ("random", 0), ("oracle", 0), ("optimal", 3), ("lspi", 0), ("a2c", 0)
    ]  # fmt: skip
    assert [s.budget for s in specs][3:] == [600, 300]


def test_v2_is_v1_with_the_maze():
    """geometry-v2 keeps every v1 experiment as it was and adds the PointMaze UMaze."""
    from smembed.benchmarks.suite.definition import DEFAULT_SUITE

    v1 = load_suite(Path(DEFAULT_SUITE).with_name("geometry-v1.yml"))
    v2 = load_suite(Path(DEFAULT_SUITE).with_name("geometry-v2.yml"))
    assert (v1.seeds, v1.checkpoints, v1.measures, v1.band) == (
        v2.seeds, v2.checkpoints, v2.measures, v2.band
    )  # fmt: skip
    for eid, exp in v1.experiments.items():
        new = v2.experiments[eid]
        assert (new.env, new.env_kwargs, new.starts, new.quality, new.competence) == (
            exp.env, exp.env_kwargs, exp.starts, exp.quality, exp.competence
        )  # fmt: skip
        for algo in v1.algorithms:
            assert v2.budget(eid, algo) == v1.budget(eid, algo), (eid, algo)
            assert new.skip.get(algo) == exp.skip.get(algo), (eid, algo)
    assert set(v2.experiments) - set(v1.experiments) == {"maze/point-umaze"}
    assert set(v2.algorithms) - set(v1.algorithms) == {"sac", "td3"}
    maze = v2.experiments["maze/point-umaze"]
    assert maze.quality == "success_rate" and maze.competence == 0.9
    assert maze.env == "SensorimotorPointMaze-UMaze-v3"
    # the off-policy learners run on the maze, and their skips elsewhere say why
    assert "sac" not in maze.skip and "td3" not in maze.skip
    for eid in ("eye/china-continuous", "eye/ballistic"):
        assert "CPU budget" in v2.experiments[eid].skip["sac"]
    assert v2.quick_experiments == v1.quick_experiments  # --quick needs no maze extra


def test_v5_is_v4_with_the_landing_check():
    """geometry-v5 changes how the report judges, not what a trial runs: every trial of v4 has
    the same definition in v5, and its reading differs only by the landing check."""
    import dataclasses

    from smembed.benchmarks.suite import fingerprint

    v4, v5 = load_suite("geometry-v4"), load_suite("geometry-v5")
    assert v5.reading.landing_check and not v4.reading.landing_check
    assert dataclasses.replace(v4.reading, landing_check=True) == v5.reading
    assert (v4.experiments.keys(), v4.algorithms, v4.seeds) == (
        v5.experiments.keys(), v5.algorithms, v5.seeds
    )  # fmt: skip
    for eid in v4.experiments:
        for algo in v4.algorithms:
            a, b = (
                fingerprint.spec_of(v4, eid, algo, 0, 1.0),
                fingerprint.spec_of(v5, eid, algo, 0, 1.0),
            )
            assert fingerprint.definition(v4, a) == fingerprint.definition(v5, b), (eid, algo)


def test_the_default_suite_without_the_maze_extra_names_it_and_quick_still_plans(monkeypatch):
    """No gymnasium-robotics: the full default run stops before anything starts, naming the
    experiment and the extra; --quick (no maze) and --experiments without it still plan."""
    import sys

    from smembed.benchmarks.suite.runner import RunConfig, plan

    monkeypatch.setitem(sys.modules, "gymnasium_robotics", None)  # import fails as if absent
    suite = load_suite()
    assert "maze/point-umaze" in suite.experiments
    with pytest.raises(SuiteError, match=r"experiments.maze/point-umaze cannot make "
                       r"SensorimotorPointMaze-UMaze-v3 here \(.*maze extra"):  # fmt: skip
        plan(RunConfig(suite=suite, seeds=1))
    assert plan(RunConfig(suite=suite, seeds=1, quick=True))
    others = [e for e in suite.experiments if not e.startswith("maze/")]
    assert plan(RunConfig(suite=suite, seeds=1, experiments=others))
