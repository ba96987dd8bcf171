"""One way to time a block: ``with timed(timings, "rollout"): ...``.

Like :mod:`smembed._checks`, this module imports nothing of ours, so every layer may use it. The
clock is ``time.perf_counter`` (monotonic, the highest resolution available).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def timed(timings: dict[str, float], key: str) -> Iterator[None]:
    """Store the wall time of the ``with`` block, in seconds, as ``timings[key]``.

    Parameters
    ----------
    timings : dict of str to float
        Where the time goes; an earlier ``timings[key]`` is replaced.
    key : str

    Examples
    --------
    >>> timings: dict[str, float] = {}
    >>> with timed(timings, "sleep"):
    ...     time.sleep(0.01)
    >>> timings["sleep"] >= 0.01
    True
    """
    t0 = time.perf_counter()
    try:
        yield
    finally:
        timings[key] = time.perf_counter() - t0
