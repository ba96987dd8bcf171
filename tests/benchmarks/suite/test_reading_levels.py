"""Reading at quality levels on synthetic learners whose truth is known (issue 28, item 4).

Each synthetic run is a quality curve over 101 policy snapshots and a geometry that is a fixed
function of quality (the same for two learners that "know the same geometry") plus a run's own
offset. The rows are what a v3 trial writes: the bisection of :func:`embedding.reading.search`
picks the evaluated snapshots, the bracket ends are embedded. The suite's own reading and
verdicts then judge them.
"""

import math

import numpy as np
import pytest

from smembed.benchmarks.suite.definition import parse_suite
from smembed.benchmarks.suite.leaderboard.levels import build_levels
from smembed.benchmarks.suite.reading import level_table, run_reads, survives
from smembed.embedding.reading import bracket, search

E_RANDOM = 0.9
N = 101
EXPERIMENTS = ("w/a", "w/b", "w/c")
LEVELS = {"below": 0.8, "competence": 0.9, "full": 1.0}


def _suite():
    exp = {
        "env": "GridWorld-v0",
        "quality": "optimality",
        "competence": 0.9,
        "budget": {"default": 100},
    }
    return parse_suite(
        {"name": "synthetic", "version": 3, "seeds": 5, "algorithms": ["fast", "slow"],
         "measures": ["graded_error"], "band": {"policies": 4},
         "reading": {"levels": LEVELS, "primary": "competence"},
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
            oracle += [{**oracle[0], "draw": k, "graded_error": 0.05 + rng.normal(0, 0.004)}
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
                g = np.clip(geometry(q) + up + rng.normal(0, 0.03) + rng.normal(0, 0.01, N), 0, 1)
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


@pytest.mark.slow
def test_learners_with_one_curve_are_not_told_apart_and_a_lifted_one_knows_more():
    """200 synthetic suites each way (issue 28: >= 95 % not told apart, >= 80 % knows more)."""
    suite, rng = _suite(), np.random.default_rng(0)
    same, lifted = [], []
    for _ in range(200):
        results, trials = synthetic_suite(rng)
        same.append(_verdict(build_levels(level_table(results, trials, suite), trials, suite, 100)))
        results, trials = synthetic_suite(rng, lift=0.1)
        lifted.append(
            _verdict(build_levels(level_table(results, trials, suite), trials, suite, 100))
        )
    told = [p["verdict"] in ("X knows more", "Y knows more") for p in same]
    assert np.mean(told) <= 0.05, [p["verdict"] for p in same]
    more = [(p["verdict"] == "X knows more") == (p["x"] == "slow") and "knows" in p["verdict"]
            for p in lifted]  # fmt: skip
    assert np.mean(more) >= 0.8, [p["verdict"] for p in lifted]
