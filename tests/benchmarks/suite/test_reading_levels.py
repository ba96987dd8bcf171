"""Reading at quality levels on synthetic learners whose truth is known (issue 28, item 4).

Each synthetic run is a quality curve over 101 policy snapshots and a geometry that is a fixed
function of quality (the same for two learners that "know the same geometry") plus a run's own
offset. The rows are what a v3 trial writes: the bisection of :func:`embedding.reading.search`
picks the evaluated snapshots, the bracket ends are embedded. The suite's own reading and
verdicts then judge them.
"""

import copy
import math

import numpy as np
import pytest

from smembed.benchmarks.suite.definition import parse_suite
from smembed.benchmarks.suite.leaderboard.levels import build_levels
from smembed.benchmarks.suite.reading import (
    SPACING,
    check_spacing,
    level_table,
    run_reads,
    survives,
)
from smembed.embedding.reading import bracket, search

E_RANDOM = 0.9
N = 101
#: Spreads of the synthetic runs, as results/suite-v2 measured them on the grids: a run's own
#: offset (the median within-cell sd of geometry at competence was 0.084, overshoot included),
#: a snapshot's jitter around its run, the optimal-policy band's draws (median sd per seed
#: 0.02) and the oracle on fresh starts.
RUN_SD, SNAPSHOT_SD, BAND_SD, FRESH_SD = 0.06, 0.01, 0.02, 0.004
#: The known margin of the lifted learner (twice a run's own spread).
LIFT = 0.12
EXPERIMENTS = ("w/a", "w/b", "w/c")
LEVELS = {"below": 0.8, "competence": 0.9, "full": 1.0}


def _suite(spacing_check=False):
    exp = {
        "env": "GridWorld-v0",
        "quality": "optimality",
        "competence": 0.9,
        "budget": {"default": 100},
    }
    return parse_suite(
        {"name": "synthetic", "version": 3, "seeds": 5, "algorithms": ["fast", "slow"],
         "measures": ["graded_error"], "band": {"policies": 4},
         "reading": {"levels": LEVELS, "primary": "competence", "spacing_check": spacing_check},
         "margin": {"floor": 0.01, "fresh_starts": 3},
         "experiments": {e: dict(exp) for e in EXPERIMENTS}}
    )  # fmt: skip


def geometry(q):
    """Geometry against quality: steep near competence, as the v2 grids measured it."""
    q = np.clip(q, 0, 1)
    return 0.1 + 0.85 * q**6


def _curve(rng, midpoint, block):
    """Quality over the snapshots: a rising logistic, held for ``block`` snapshots at a time."""
    t = np.arange(N) / (N - 1)
    q = 1 / (1 + np.exp(-(t - midpoint) / 0.08))
    q = np.clip((q - q[0]) / (q[-1] - q[0]) * 1.02, 0, 1) + rng.normal(0, 0.004, N)
    held = q[(np.arange(N) // block) * block]
    held[-1] = q[-1]
    return np.clip(held, 0, 1)


def _rows(tid, algo, exp, seed, q, g):
    """The rows a levels trial writes for one run: evaluated snapshots, bracket ends embedded."""
    evaluated = search(lambda i: float(q[i]), N, list(LEVELS.values()), 10)
    embed = {0, N - 1}
    for level in LEVELS.values():
        for stride in (1, 2):
            b = bracket(evaluated, level, stride, N - 1)
            embed |= {i for i in (b.lower, b.upper) if i is not None}
    rows = []
    for i in sorted(evaluated.keys() | embed):
        row = {"trial": tid, "experiment": exp, "algo": algo, "seed": seed, "budget": 100,
               "checkpoint": i, "timesteps": i, "optimality": float(q[i]),
               "embedded": int(i in embed)}  # fmt: skip
        if i in embed:
            row["graded_error"] = (1 - g[i]) * E_RANDOM
        rows.append(row)
    return rows


def synthetic_suite(rng, lift=0.0):
    """Rows and trials of a suite with learners ``fast`` and ``slow`` (``slow`` lifted)."""
    results, trials = [], {}

    def add(tid, rows):
        results.extend(rows)
        trials[tid] = {"trial": tid, "algo": rows[0]["algo"], "experiment": rows[0]["experiment"],
                       "status": "done"}  # fmt: skip

    for exp in EXPERIMENTS:
        for seed in range(5):
            base = {"experiment": exp, "seed": seed, "budget": 100, "checkpoint": 0,
                    "timesteps": 0, "embedded": 1}  # fmt: skip
            add(f"{exp}|random|{seed}",
                [{**base, "trial": f"{exp}|random|{seed}", "algo": "random", "optimality": 0.05,
                  "graded_error": E_RANDOM}])  # fmt: skip
            oracle = [{**base, "trial": f"{exp}|oracle|{seed}", "algo": "oracle",
                       "optimality": 1.0, "graded_error": 0.05}]  # fmt: skip
            oracle += [{**oracle[0], "draw": k, "graded_error": 0.05 + rng.normal(0, FRESH_SD)}
                       for k in range(1, 4)]  # fmt: skip
            add(f"{exp}|oracle|{seed}", oracle)
            add(
                f"{exp}|optimal|{seed}",
                [
                    {
                        **base,
                        "trial": f"{exp}|optimal|{seed}",
                        "algo": "optimal",
                        "optimality": 1.0,
                        "draw": k,
                        "graded_error": 0.06 + rng.normal(0, 0.004),
                    }
                    for k in range(4)
                ],
            )
            for algo, midpoint, block, up in (("fast", 0.35, 1, 0.0), ("slow", 0.65, 8, lift)):
                q = _curve(rng, midpoint + rng.normal(0, 0.03), block)
                noise = rng.normal(0, RUN_SD) + rng.normal(0, SNAPSHOT_SD, N)
                g = np.clip(geometry(q) + up + noise, 0, 1)
                add(f"{exp}|{algo}|{seed}", _rows(f"{exp}|{algo}|{seed}", algo, exp, seed, q, g))
    return results, trials


def _verdict(lb):
    (pair,) = [p for p in lb.pairs if {p["x"], p["y"]} == {"fast", "slow"}]
    return pair


def test_a_read_is_interpolated_to_the_level_between_its_bracket():
    suite = _suite()
    rows = _rows("w/a|fast|0", "fast", "w/a", 0, q := np.linspace(0, 1, N), geometry(q))
    s = run_reads(
        rows, suite.experiments["w/a"], {"random_graded_error": E_RANDOM}, ["graded_error"]
    )
    assert s["reached_competence"] and s["q_lo_competence"] < 0.9 <= s["q_hi_competence"]
    assert s["score_graded_error_competence"] == pytest.approx(geometry(0.9), abs=2e-3)
    assert s["score_graded_error_full"] == pytest.approx(geometry(1.0))
    # the untrained policy and the final one are read too
    assert s["start_score_graded_error"] == pytest.approx(geometry(0.0))
    assert s["final_score_graded_error"] == pytest.approx(geometry(1.0))


def test_a_run_that_never_reaches_a_level_is_censored_there():
    suite = _suite()
    q = np.linspace(0, 0.85, N)
    rows = _rows("w/a|fast|0", "fast", "w/a", 0, q, geometry(q))
    s = run_reads(
        rows, suite.experiments["w/a"], {"random_graded_error": E_RANDOM}, ["graded_error"]
    )
    assert s["reached_below"] and not s["reached_competence"]
    assert math.isnan(s["score_graded_error_competence"]) and s["censored_at"] == N - 1


def test_a_reversal_at_an_adjacent_level_is_no_verdict():
    assert survives("X knows more", {"below": 0.02, "full": 0.01}, True) == ("X knows more", [])
    assert (
        survives("X knows more", {"below": 0.02, "full": -0.01}, True)[0] == "depends on the level"
    )
    assert survives("Y knows more", {"below": -0.02}, False) == ("Y knows more", [])
    assert survives("X knows more", {"below": math.nan}, True)[0] == "depends on the level"
    assert survives("within the spread", {"below": -1.0}, True)[0] == "within the spread"


def test_the_spacing_check_withholds_a_verdict_the_half_read_does_not_give():
    def pair(x, y, verdict):
        return {"x": x, "y": y, "verdict": verdict}

    pairs = [pair("a", "b", "X knows more"), pair("a", "c", "X knows more"),
             pair("b", "c", "Y knows more"), pair("c", "d", "within the spread"),
             pair("a", "d", "X knows more")]  # fmt: skip
    # the half read lists (c, b) the other way round and lacks (a, d)
    half = [pair("a", "b", "X knows more"), pair("a", "c", "not told apart"),
            pair("c", "b", "X knows more"), pair("c", "d", "X knows more")]  # fmt: skip
    check_spacing(pairs, half)
    assert [p["verdict"] for p in pairs] == [
        "X knows more",
        SPACING,
        "Y knows more",
        "within the spread",
        SPACING,
    ]
    assert pairs[1]["verdict_all"] == "X knows more"
    assert pairs[1]["verdict_half"] == "not told apart"
    assert pairs[2]["verdict_half"] == "Y knows more"  # oriented as the pair
    assert pairs[4]["verdict_half"] == "not ranked on every other snapshot"


@pytest.mark.slow
def test_learners_with_one_curve_are_not_told_apart_and_a_lifted_one_knows_more():
    """200 synthetic suites each way (issue 28: >= 95 % not told apart, >= 80 % knows more).

    Judged twice, by v3's rule and with v4's spacing check, which may only withhold verdicts.
    """
    rng = np.random.default_rng(0)
    v3, v4 = _suite(), _suite(spacing_check=True)
    same, lifted = {"v3": [], "v4": []}, {"v3": [], "v4": []}
    for i in range(200):
        for lift, out in ((0.0, same), (LIFT, lifted)):
            results, trials = synthetic_suite(rng, lift=lift)
            lb = build_levels(level_table(results, trials, v3), trials, v3, 300)
            checked = copy.deepcopy(lb.pairs)  # v4's verdicts from the same boards
            check_spacing(checked, lb.half_pairs)
            out["v3"].append(_verdict(lb))
            out["v4"].append(next(p for p in checked if {p["x"], p["y"]} == {"fast", "slow"}))
            if i == 0:  # and what build_levels gives a suite with the check
                lb4 = build_levels(level_table(results, trials, v4), trials, v4, 300)
                assert [p["verdict"] for p in lb4.pairs] == [p["verdict"] for p in checked]
    for k in ("v3", "v4"):
        told = [p["verdict"] in ("X knows more", "Y knows more") for p in same[k]]
        assert np.mean(told) <= 0.05, (k, [p["verdict"] for p in same[k]])
        more = [(p["verdict"] == "X knows more") == (p["x"] == "slow") and "knows" in p["verdict"]
                for p in lifted[k]]  # fmt: skip
        assert np.mean(more) >= 0.8, (k, [p["verdict"] for p in lifted[k]])
    withheld = [p["verdict"] == SPACING for p in same["v4"] + lifted["v4"]]
    pairs = zip(same["v3"] + lifted["v3"], same["v4"] + lifted["v4"], strict=True)
    kept = [a["verdict"] == b["verdict"] or b["verdict"] == SPACING for a, b in pairs]
    assert all(kept)  # the check changes a verdict only into "depends on the snapshot spacing"
    assert np.mean(withheld) < 0.2, np.mean(withheld)


# -- the trials of a levels-format suite (real training, no Ray) ---------------------------------
TINY_V3 = __import__("pathlib").Path(__file__).with_name("tiny-v3.yml")


@pytest.mark.slow
def test_a_levels_trial_writes_quality_rows_and_embeds_the_brackets():
    from smembed.benchmarks.suite.definition import load_suite
    from smembed.benchmarks.suite.trial import TrialSpec, run_trial

    suite = load_suite(TINY_V3)
    exp = suite.experiments["grid/zigzag"]
    assert list(exp.levels) == ["below", "competence", "full"] and exp.levels["competence"] == 0.9
    rows = []
    spec = TrialSpec(exp, "a2c", 0, suite.budget(exp.id, "a2c"), 2, 0, suite.reading)
    result = run_trial(spec, rows.append)
    assert result["status"] == "done" and result["n_rows"] == len(rows)
    marks = [r["checkpoint"] for r in rows]
    assert marks == sorted(set(marks)) and marks[0] == 0
    embedded = [r for r in rows if r["embedded"]]
    assert {marks[0], marks[-1]} <= {r["checkpoint"] for r in embedded} and len(embedded) < len(
        rows
    )
    # the report's reading finds every bracket end embedded
    reads = run_reads(rows, exp, {"random_graded_error": 0.9, "random_procrustes_error": 0.9},
                      suite.measures)  # fmt: skip
    assert reads["unreadable"] == 0
    for name in exp.levels:
        if reads[f"reached_{name}"]:
            assert math.isfinite(reads[f"score_graded_error_{name}"])


@pytest.mark.slow
def test_an_eye_trial_normalises_with_the_references_own_scores():
    """The learner's bisection normalises by the random walk's and the oracle's mean scores on
    the same starts: the reference trials' own numbers, written into every row."""
    from smembed.benchmarks.suite.definition import load_suite
    from smembed.benchmarks.suite.trial import DRAW, TrialSpec, run_trial

    suite = load_suite(TINY_V3)
    exp = suite.experiments["eye/small"]
    assert exp.levels == {"below": 0.5, "competence": 0.8, "full": 0.95}
    refs = {}
    for algo in ("random", "oracle"):
        rows = []
        run_trial(TrialSpec(exp, algo, 1, 1, 2, 0, suite.reading), rows.append)
        refs[algo] = rows
    # the oracle: its row on the trial's starts, then 2 fresh draws of starts
    assert [r.get(DRAW) for r in refs["oracle"]] == [None, 1, 2]
    assert len({round(r["graded_error"], 12) for r in refs["oracle"]}) == 3
    assert len(refs["random"]) == 1
    rows = []
    run_trial(TrialSpec(exp, "ppo", 1, 600, 2, 0, suite.reading), rows.append)
    assert rows and all(r["ref_random_score"] == refs["random"][0]["mean_score"] for r in rows)
    assert all(r["ref_oracle_score"] == refs["oracle"][0]["mean_score"] for r in rows)


# -- the pose echo: a null-model reference trial of a levels-format suite (issue 33) -------------
def test_a_levels_suite_measures_the_pose_echo_and_an_older_one_does_not():
    from smembed.benchmarks.suite.definition import DEFAULT_SUITE, ECHO, load_suite
    from smembed.benchmarks.suite.plan import RunConfig, plan

    v3 = load_suite(TINY_V3)
    v2 = load_suite(DEFAULT_SUITE.with_name("geometry-v2.yml"))
    assert v3.levels_format and not v2.levels_format
    algos = lambda suite: {s.algo for s in plan(RunConfig(suite=suite, seeds=1))}  # noqa: E731
    assert ECHO in algos(v3) and ECHO not in algos(v2)


def test_an_echo_trial_acts_on_the_learners_observation_and_differs_by_seed():
    from smembed.benchmarks.suite.definition import ECHO, load_suite
    from smembed.benchmarks.suite.trial import TrialSpec, run_trial

    suite = load_suite(TINY_V3)
    exp = suite.experiments["grid/zigzag"]
    runs = []
    for seed in (0, 1):
        rows = []
        assert (
            run_trial(TrialSpec(exp, ECHO, seed, 1, 2, 0, suite.reading), rows.append)["status"]
            == "done"
        )
        assert len(rows) == 1 and rows[0]["algo"] == ECHO  # one draw a seed, no fresh starts
        runs.append(rows[0])
    assert all(0.0 <= r["graded_error"] <= 1.0 for r in runs)
    # another seed, another map (and other starts are not drawn: the grid uses every cell)
    assert runs[0]["graded_error"] != runs[1]["graded_error"]
    done = {r["trial"]: {"status": "done"} for r in runs}
    reads = level_table(runs, done, suite)
    assert [r["algo"] for r in reads] == [ECHO, ECHO]  # read as a reference: its final policy
