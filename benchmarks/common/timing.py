"""Timing helpers shared by the ``smembed bench`` targets and experiments: warm-up, repeats, median.

:func:`rollout_rate` and :func:`plain_rate` put a measurement's rollouts beside plain stepping of
the same env (``smembed bench maze``, ``smembed reproduce beyond-maze``).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np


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


def rollout_rate(policy: Any, env: Any, starts: Any, repeats: int = 5) -> tuple[float, int]:
    """Median steps/s of :func:`embedding.rollouts.rollout` from ``starts``; steps of one rollout.

    The rollouts are seeded (0), so every repeat takes the same steps.
    """
    from smembed.embedding.rollouts import rollout

    steps = int(rollout(policy, env, starts, seed=0).lengths.sum())
    t = median_time(lambda: rollout(policy, env, starts, seed=0), repeats=repeats, warmup=0)
    return steps / t, steps


def plain_rate(env: Any, steps: int, repeats: int = 5, actions: Any = None) -> float:
    """Median steps/s of ``env`` stepped ``steps`` times in a plain loop, resetting at episode ends.

    The actions (default: uniform over the env's bounded ``Box``) are drawn before the clock
    starts.
    """
    if actions is None:
        space = env.action_space
        rng = np.random.default_rng(0)
        actions = rng.uniform(space.low, space.high, (steps, *space.shape)).astype(space.dtype)
    env.reset(seed=0)
    step, reset = env.step, env.reset

    def run() -> None:
        for a in actions:
            _, _, terminated, truncated, _ = step(a)
            if terminated or truncated:
                reset()

    return steps / median_time(run, repeats=repeats, warmup=1)
