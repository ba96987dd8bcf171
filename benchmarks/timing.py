"""Timing helpers shared by the ``smembed bench`` targets: warm-up, repeats, median."""

from __future__ import annotations

import os
import statistics
import sys
import time
from collections.abc import Callable


def machine() -> str:
    """Return the machine a benchmark ran on, as its first line says: ``2 CPUs (model name)``."""
    name = sys.platform
    try:
        with open("/proc/cpuinfo") as f:
            name = next(
                (line.split(":", 1)[1].strip() for line in f if line.startswith("model name")),
                name,
            )
    except OSError:
        pass
    return f"{os.cpu_count()} CPUs ({name})"


def median_time(fn: Callable[[], object], repeats: int = 5, warmup: int = 1) -> float:
    """Median wall time of ``fn()`` in seconds over ``repeats`` runs after ``warmup`` runs."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1; got {repeats}.")
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)
