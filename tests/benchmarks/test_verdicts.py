"""Every reproduction's verdict starts with ``held_phrase`` (benchmarks/reproduce/config.py)."""

import pytest

from smembed.benchmarks.reproduce.config import held_phrase


@pytest.mark.parametrize(
    "k, n, expected",
    [(3, 3, "held"), (1, 3, "partly held"), (0, 3, "did not hold"), (0, 0, "held")],
)
def test_every_some_or_none(k, n, expected):
    assert held_phrase(k, n) == expected


def test_counts_are_filled_in_and_other_braces_left_alone():
    phrases = {"every": "held on all {n}", "some": "held on {k} of {n} ({a}, {b})", "none": "no"}
    assert held_phrase(2, 2, **phrases) == "held on all 2"
    assert held_phrase(1, 4, **phrases) == "held on 1 of 4 ({a}, {b})"  # names, not fields
    assert held_phrase(0, 4, **phrases) == "no"
