"""The paper's claim per world (benchmarks.suite.claim) on runs whose answer is known."""

import numpy as np
import pytest

from smembed.benchmarks.suite.claim import CLAIM_RULE, claim_table, judge_claim
from smembed.benchmarks.suite.definition import parse_suite


def _suite():
    exp = {"env": "GridWorld-v0", "quality": "optimality", "budget": {"default": 10}}
    return parse_suite(
        {"name": "c", "version": 1, "measures": ["graded_error"],
         "experiments": {"grid/falls": dict(exp), "grid/rises": dict(exp), "eye/few": dict(exp)}}
    )  # fmt: skip


def _rows(exp, seed, slope, rng, n=6):
    q = np.linspace(0.05, 1.0, n)
    e = 0.5 + slope * q + rng.normal(0, 0.01, n)
    tid = f"{exp}|ppo|{seed}"
    return tid, [
        {"trial": tid, "experiment": exp, "algo": "ppo", "seed": seed, "checkpoint": i,
         "timesteps": i, "optimality": float(q[i]), "graded_error": float(e[i])}
        for i in range(n)
    ]  # fmt: skip


def test_the_claim_holds_where_the_error_falls_and_is_refuted_where_it_rises():
    rng = np.random.default_rng(0)
    results, trials = [], {}
    for exp, slope, seeds in (
        ("grid/falls", -0.4, 12),
        ("grid/rises", 0.4, 12),
        ("eye/few", -0.4, 3),
    ):
        for seed in range(seeds):
            tid, rows = _rows(exp, seed, slope, rng)
            results += rows
            trials[tid] = {"status": "done", "algo": "ppo", "experiment": exp}
    table = {r["world"]: r for r in claim_table(results, trials, _suite())}
    assert table["grid/falls"]["verdict"] == "held" and table["grid/falls"]["median_rho"] < -0.9
    assert table["grid/rises"]["verdict"] == "refuted"
    assert table["eye/few"]["verdict"] == "not testable" and table["eye/few"]["runs"] == 3
    assert table["grid (all)"]["runs"] == 24 and table["grid (all)"]["verdict"] == "not settled"


def test_a_coin_flip_of_signs_is_not_settled():
    assert judge_claim([-0.5, 0.5] * 6)["verdict"] == "not settled"
    assert "Declared before any geometry-v3 result" in CLAIM_RULE


@pytest.mark.parametrize("bad", [[], [np.nan] * 12])
def test_no_run_is_not_testable(bad):
    assert judge_claim(bad)["verdict"] == "not testable"


def test_the_levels_summary_tables_the_claim_per_world_with_its_rule():
    from smembed.benchmarks.suite.claim import CLAIM_RULE, judge_claim
    from smembed.benchmarks.suite.leaderboard.levels_summary import claim_md

    assert claim_md([]) == ""
    held = {"world": "grid/x", "measure": "graded_error", **judge_claim([-0.9] * 12)}
    refuted = {"world": "maze/y", "measure": "graded_error", **judge_claim([0.8] * 12)}
    text = claim_md([held, refuted])
    assert "| grid/x | `graded_error` | 12 | 12 / 0 | -0.90 |" in text and "| held |" in text
    assert "| maze/y |" in text and "| refuted |" in text and CLAIM_RULE in text
