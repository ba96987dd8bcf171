"""The suite's read with bridges (`reading.bridge_steps`) on synthetic learners that jump.

A synthetic learner's quality is held for ``block`` snapshots and then jumps, as a PPO rollout
or a DQN stretch does; the policies between two snapshots have the quality and the geometry of
the straight line between them, and geometry is a convex function of quality (steep near
competence, as the grids measured it). The rows are what a bridged trial writes
(:func:`embedding.bridges.read_points` picks the bridges and the points read between, which are
embedded); the suite's :func:`benchmarks.suite.reading.run_reads` reads them back.
"""

import math

import numpy as np
import pytest

from smembed.benchmarks.suite.definition import SuiteError, parse_suite
from smembed.benchmarks.suite.fingerprint import definition
from smembed.benchmarks.suite.fingerprint import spec_of as spec
from smembed.benchmarks.suite.reading import is_bridge, run_reads
from smembed.embedding.bridges import read_points
from smembed.embedding.reading import BRIDGE_COLUMNS, bracket, search

E_RANDOM, N = 0.9, 101
LEVELS = {"below": 0.8, "competence": 0.9, "full": 1.0}
REF = {"random_graded_error": E_RANDOM}


def _suite(**reading):
    return parse_suite(
        {"name": "synthetic", "version": 5, "seeds": 1, "algorithms": ["ppo"],
         "measures": ["graded_error"],
         "reading": {"levels": LEVELS, "primary": "competence", **reading},
         "experiments": {"w/a": {"env": "GridWorld-v0", "quality": "optimality",
                                 "competence": 0.9, "budget": {"default": 100}}}}
    )  # fmt: skip


def geometry(q):
    return 0.1 + 0.85 * np.clip(q, 0, 1) ** 6


def _jumping(block, start):
    """Quality over the snapshots: a straight rise held for ``block`` snapshots at a time."""
    q = np.clip(np.linspace(start, 1.3, N), 0, 1)
    return q[(np.arange(N) // block) * block]


def _rows(q, steps, offset=0.0):
    """The rows of one bridged run (a bridge's quality and geometry: the segment's)."""
    evaluated = search(lambda i: float(q[i]), N, list(LEVELS.values()))
    brackets = {(n, s): bracket(evaluated, v, s, N - 1) for n, v in LEVELS.items() for s in (1, 2)}
    bridges, reads = read_points(
        brackets, evaluated, LEVELS,
        lambda lo, hi, a: float(q[lo] + a * (q[hi] - q[lo])), steps, 0.01,
    )  # fmt: skip
    ends = {p for pair in reads.values() for p in pair if p is not None}
    embed = {0, N - 1} | {i for b in brackets.values() for i in (b.lower, b.upper) if i is not None}
    base = {"trial": "w/a|ppo|0", "experiment": "w/a", "algo": "ppo", "seed": 0, "budget": 100}
    rows = []
    for i in sorted(evaluated.keys() | embed):
        rows.append({**base, "checkpoint": i, "timesteps": i, "optimality": float(q[i]),
                     "embedded": int(i in embed)})  # fmt: skip
        if i in embed:
            rows[-1]["graded_error"] = (1 - geometry(q[i]) - offset) * E_RANDOM
    for key, quality in bridges.items():
        lo, hi, alpha = key
        rows.append({**base, "checkpoint": lo, "timesteps": lo + alpha * (hi - lo),
                     "optimality": quality, "embedded": int(key in ends),
                     **dict(zip(BRIDGE_COLUMNS, key, strict=True))})  # fmt: skip
        if key in ends:
            rows[-1]["graded_error"] = (1 - geometry(quality) - offset) * E_RANDOM
    return rows


@pytest.mark.parametrize("block", [4, 8, 13])
def test_a_jumping_learner_is_read_at_the_level_with_bridges(block):
    exp = _suite(bridge_steps=4).experiments["w/a"]
    rows = _rows(q := _jumping(block, 0.0), steps=4)
    assert any(is_bridge(r) for r in rows)
    bridged = run_reads(rows, exp, REF, ["graded_error"], bridged=True)
    plain = run_reads([r for r in rows if not is_bridge(r)], exp, REF, ["graded_error"])
    for level in ("below", "competence"):
        value = LEVELS[level]
        truth = geometry(value)
        for sfx in ("", "_half"):
            key = f"{level}{sfx}"
            # the read point is within the tolerance above the level, the read at the truth
            assert value <= bridged[f"q_read_{key}"] <= value + 0.01
            assert bridged[f"score_graded_error_{key}"] == pytest.approx(truth, abs=0.01)
            assert bridged[f"q_hi_{key}"] == plain[f"q_hi_{key}"]  # the same snapshots
        # where the bracket is wide, the read between its snapshots is further off
        if bridged[f"q_hi_{level}"] - bridged[f"q_lo_{level}"] > 0.1:
            err_plain = abs(plain[f"score_graded_error_{level}"] - truth)
            assert abs(bridged[f"score_graded_error_{level}"] - truth) < err_plain
    assert bridged["n_bridges"] == sum(is_bridge(r) for r in rows) and bridged["unreadable"] == 0
    assert q[-1] == 1.0 and bridged["score_graded_error_full"] == pytest.approx(geometry(1.0))


def test_without_bridge_rows_a_bridged_read_is_between_the_snapshots():
    exp = _suite(bridge_steps=4).experiments["w/a"]
    rows = [r for r in _rows(_jumping(8, 0.0), steps=4) if not is_bridge(r)]
    bridged = run_reads(rows, exp, REF, ["graded_error"], bridged=True)
    plain = run_reads(rows, exp, REF, ["graded_error"])
    for key in ("below", "competence", "full", "below_half"):
        assert bridged[f"score_graded_error_{key}"] == pytest.approx(
            plain[f"score_graded_error_{key}"]
        )
        assert bridged[f"q_read_{key}"] == bridged[f"q_hi_{key}"]


def test_a_bridge_read_but_not_embedded_is_unreadable():
    exp = _suite(bridge_steps=4).experiments["w/a"]
    rows = _rows(_jumping(8, 0.0), steps=4)
    for r in rows:
        if is_bridge(r) and r["embedded"]:
            r.pop("graded_error")
    assert run_reads(rows, exp, REF, ["graded_error"], bridged=True)["unreadable"] > 0


def test_bridge_settings_are_checked_and_recorded_only_where_set():
    with pytest.raises(SuiteError, match=r"reading\.bridge_steps must be an int >= 0; got -1"):
        _suite(bridge_steps=-1)
    with pytest.raises(SuiteError, match=r"reading\.bridge_tolerance must be a number in \(0, 1\)"):
        _suite(bridge_steps=2, bridge_tolerance=0)
    old, new = _suite(), _suite(bridge_steps=4)
    # a suite recorded before bridges existed keeps its definition; one with them records them
    assert not any("bridge" in k for k in definition(old, spec(old, "w/a", "ppo", 0, 1.0), False))
    fields = definition(new, spec(new, "w/a", "ppo", 0, 1.0), False)
    assert fields["reading.bridge_steps"] == 4 and "reading.bridge_tolerance" not in fields
    assert math.isclose(new.reading.bridge_tolerance, 0.01)


@pytest.mark.parametrize(
    ("alpha", "bridge"),
    [(0.25, True), ("0.25", True), ("", False), (None, False), ("nan", False), (math.nan, False),
     ("x", False)],
)  # fmt: skip
def test_the_row_key_and_the_reading_tell_a_bridge_alike(alpha, bridge):
    """One test of "is a bridge" (is_bridge_row): the results' keys and the reads agree."""
    from smembed.benchmarks.suite.reading import is_bridge
    from smembed.benchmarks.suite.trial import row_key
    from smembed.embedding.bridges import is_bridge_row

    row = {"trial": "t", "checkpoint": 3, "bridge_hi": 4, "bridge_alpha": alpha}
    assert is_bridge_row(row) is bridge and is_bridge(row) is bridge
    assert (row_key(row)[1] != "3") is bridge
