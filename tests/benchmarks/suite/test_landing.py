"""The within-run test of whether a read depends on where its snapshot landed (LANDING_RULE)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from smembed.benchmarks.suite.leaderboard.landing import (
    DEPENDS,
    FREE,
    TOO_FEW,
    UNDECIDED,
    landing,
    landing_table,
    slope_interval,
    verdict,
)
from smembed.benchmarks.suite.reading import LANDING, check_landing

LEVEL = 0.9
M = "graded_error"


def _reads(n: int, within: float, between: float, seed: int = 0, same: int = 0) -> list[dict]:
    """``n`` runs over 4 (learner, experiment) cells of grid/x and grid/y.

    Each run lands its upper end ``over`` above the level and its half read ``dq`` further;
    its read is ``between * over`` plus noise, and its half read moves by ``within * dq``.
    ``same``: runs (the first ones) whose half read has the same upper end.
    """
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        over = rng.uniform(0, 0.1)
        dq = 0.0 if i < same else rng.uniform(-0.08, 0.08)
        read = 0.5 + between * over + rng.normal(0, 0.005)
        out.append(
            {"algo": "ab"[i % 2], "experiment": f"grid/{'xy'[(i // 2) % 2]}", "seed": i,
             "reached_competence": True, "reached_competence_half": True,
             "q_hi_competence": LEVEL + over, "q_hi_competence_half": LEVEL + over + dq,
             f"score_{M}_competence": read,
             f"score_{M}_competence_half": read + within * dq + rng.normal(0, 0.005)}
        )  # fmt: skip
    return out


def _run(reads: list[dict]) -> dict[str, dict]:
    levels = {"competence": {"grid/x": LEVEL, "grid/y": LEVEL}}
    rows = landing(reads, levels, {"competence": ["a", "b"]}, M)
    return {r["scope"]: r for r in rows}


def test_a_read_that_moves_with_its_landing_point_is_caught():
    got = _run(_reads(80, within=1.0, between=1.0))
    for scope in ("all", "grid"):
        assert got[scope]["verdict"] == DEPENDS
        assert got[scope]["rho_within"] > 0.8
        assert got[scope]["slope_low"] < 1.0 < got[scope]["slope_high"]


def test_runs_that_differ_do_not_make_the_reading_depend_on_its_landing_point():
    # 400 runs: a free read's within-run rho has a standard deviation of 0.05, so its chance
    # of passing 0.15 is about 0.3 % (with 80 it would be about 18 %: the rule is conservative)
    got = _run(_reads(400, within=0.0, between=2.0))["all"]
    assert got["verdict"] == FREE
    assert got["slope_between"] == pytest.approx(2.0, abs=0.3)
    assert got["rho_between"] > 0.8
    assert got["slope_low"] < 0 < got["slope_high"]


def test_no_dependence_anywhere_is_undecided_not_free():
    """Where the runs show no dependence either, the test has nothing to tell apart."""
    got = _run(_reads(80, within=0.0, between=0.0))["all"]
    assert got["verdict"] == UNDECIDED


def test_runs_whose_upper_end_is_the_same_are_left_out():
    got = _run(_reads(40, within=1.0, between=1.0, same=25))["all"]
    assert got["runs"] == 15
    assert got["verdict"] == TOO_FEW


def test_a_run_not_reached_on_every_other_snapshot_is_left_out():
    reads = _reads(30, within=1.0, between=1.0)
    for s in reads[:15]:
        s["reached_competence_half"] = False
    assert _run(reads)["all"]["runs"] == 15


@pytest.mark.parametrize(
    ("n", "rho", "within", "between", "want"),
    [
        (19, 0.0, (0.0, -0.1, 0.1), 1.0, TOO_FEW),
        (20, 0.1, (0.0, -0.1, 0.1), 1.0, FREE),
        (20, 0.2, (0.0, -0.1, 0.1), 1.0, UNDECIDED),  # |rho| too large to call it free
        (20, 0.3, (0.5, 0.2, 0.9), 0.6, DEPENDS),
        (20, -0.3, (-0.5, -0.9, -0.2), -0.6, DEPENDS),
        (20, 0.3, (0.5, 0.2, 0.9), -0.6, UNDECIDED),  # the other side of the runs' slope
        (20, 0.1, (0.0, -0.1, 0.1), math.nan, TOO_FEW),
    ],
)
def test_verdict_follows_the_declared_rule(n, rho, within, between, want):
    assert verdict(n, rho, within, between) == want


def test_the_table_names_every_scope_with_runs():
    table = landing_table(list(_run(_reads(30, within=1.0, between=1.0)).values()))
    assert "| competence | all | 30 |" in table
    assert "| competence | grid | 30 |" in table
    assert landing_table([]) == "No run's two upper ends differ."


# -- the landing check (LANDING_CHECK) -----------------------------------------------------------
def _pair(verdict="X knows more", low=0.05, high=0.09, d=0.1):
    return {"x": "a", "y": "b", "verdict": verdict, "difference_low": low,
            "difference_high": high, "margin": 0.03, "overshoot_difference": d}  # fmt: skip


@pytest.mark.parametrize(
    ("pair", "interval", "want", "added"),
    [
        # X landed 0.1 further above the level; the reading could add up to 0.3 * 0.1 = 0.03
        (_pair(), (0.1, 0.3), LANDING, (0.0, 0.03)),
        (_pair(), (0.0, 0.1), "X knows more", (0.0, 0.01)),
        # X landed lower: a rising reading favours Y, so it can only have cut X's lead
        (_pair(d=-0.1), (0.1, 0.3), "X knows more", (-0.03, 0.0)),
        # an interval across 0 counts both ways
        (_pair(d=-0.1), (-0.3, 0.1), LANDING, (-0.01, 0.03)),
        (_pair("Y knows more", -0.09, -0.05, -0.1), (0.1, 0.3), LANDING, (-0.03, 0.0)),
        (_pair("Y knows more", -0.09, -0.05, 0.1), (0.1, 0.3), "Y knows more", (0.0, 0.03)),
        (_pair("within the spread"), (0.1, 0.3), "within the spread", (0.0, 0.03)),
    ],
)
def test_the_landing_check_withholds_what_the_reading_could_have_made(pair, interval, want, added):
    before = pair["verdict"]
    check_landing([pair], interval)
    assert pair["verdict"] == want
    assert pair["verdict_before_landing"] == before
    assert (pair["landing_added_low"], pair["landing_added_high"]) == pytest.approx(added)
    assert pair["landing"] == ""


def test_a_verdict_the_landing_check_cannot_test_stands_and_is_counted():
    pairs = [_pair(), _pair("not told apart"), _pair(d=math.nan)]
    check_landing(pairs[:2], None)
    check_landing(pairs[2:], (0.1, 0.3))
    assert [p["verdict"] for p in pairs] == ["X knows more", "not told apart", "X knows more"]
    assert [p["landing"] for p in pairs] == ["unchecked", "", "unchecked"]


def test_the_check_takes_the_scopes_interval_or_every_domains():
    reads = _reads(30, within=1.0, between=1.0)
    for s in reads[:12]:
        s["experiment"] = "eye/x"
    rows = landing(reads, {"competence": {"grid/x": LEVEL, "grid/y": LEVEL, "eye/x": LEVEL}},
                   {"competence": ["a", "b"]}, M)  # fmt: skip
    by = {r["scope"]: r for r in rows}
    assert by["grid"]["runs"] == 18 and by["eye"]["runs"] == 12  # both under 20: every domain's
    assert slope_interval(rows, "competence", "grid") == (by["all"]["slope_low"],
                                                          by["all"]["slope_high"])  # fmt: skip
    assert slope_interval(rows, "below", "grid") is None
    few = landing(reads[:15], {"competence": {"grid/x": LEVEL, "grid/y": LEVEL, "eye/x": LEVEL}},
                  {"competence": ["a", "b"]}, M)  # fmt: skip
    assert slope_interval(few, "competence", "all") is None
