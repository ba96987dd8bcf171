import time

import pytest

from smembed._timing import timed


def test_timed_stores_the_block_time_and_replaces_an_earlier_one():
    timings = {"sleep": 99.0, "other": 1.0}
    with timed(timings, "sleep"):
        time.sleep(0.02)
    assert 0.02 <= timings["sleep"] < 99.0 and timings["other"] == 1.0


def test_timed_stores_the_time_when_the_block_raises(monkeypatch):
    import types

    from smembed import _timing

    clock = iter([10.0, 12.5])  # the block starts at 10 s and raises at 12.5 s
    monkeypatch.setattr(_timing, "time", types.SimpleNamespace(perf_counter=lambda: next(clock)))
    timings: dict[str, float] = {}
    with pytest.raises(RuntimeError, match="boom"), timed(timings, "failing"):
        raise RuntimeError("boom")
    assert timings["failing"] == 2.5
