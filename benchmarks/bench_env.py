"""``smembed bench env``: environment steps per second against FrozenLake-v1, in the same run.

Every environment is made with ``gym.make`` (so with gymnasium's default wrappers) and stepped
with random actions from its own seeded action space, resetting on episode end; FrozenLake-v1
(``is_slippery=False``) is measured in the same process, and the ratio is ours / FrozenLake's.
"""

from __future__ import annotations

import argparse
from typing import Any

#: (label, env id, kwargs) of every environment the benchmark measures. Later envs add rows.
CASES: list[tuple[str, str, dict[str, Any]]] = [
    ("GridWorld-v0 open", "GridWorld-v0", {"layout": "open"}),
    (
        "GridWorld-v0 four-rooms, 8 actions",
        "GridWorld-v0",
        {"layout": "four-rooms", "n_actions": 8},
    ),
]
PEER = ("FrozenLake-v1", "FrozenLake-v1", {"is_slippery": False})


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    parser.add_argument("--steps", type=int, default=100_000, help="steps per repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats (the median is reported)")


def steps_per_second(env_id: str, kwargs: dict[str, Any], steps: int, repeats: int) -> float:
    """Median steps/s of ``gym.make(env_id, **kwargs)`` under random actions."""
    import gymnasium as gym

    import envs  # noqa: F401  (registers our ids)
    from benchmarks.timing import median_time

    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    sample, step, reset = env.action_space.sample, env.step, env.reset

    def run() -> None:
        for _ in range(steps):
            _, _, terminated, truncated, _ = step(sample())
            if terminated or truncated:
                reset()

    t = median_time(run, repeats=repeats, warmup=1)
    env.close()
    return steps / t


def run(args: argparse.Namespace) -> int:
    """Measure every case and the peer; print a table with the ratios."""
    from benchmarks.timing import format_table

    if args.steps < 1 or args.repeats < 1:
        raise SystemExit(f"--steps and --repeats must be >= 1; got {args.steps}, {args.repeats}.")
    peer = steps_per_second(PEER[1], PEER[2], args.steps, args.repeats)
    rows = [[PEER[0] + " (peer)", f"{peer:,.0f}", "1.00"]]
    for label, env_id, kwargs in CASES:
        ours = steps_per_second(env_id, kwargs, args.steps, args.repeats)
        rows.append([label, f"{ours:,.0f}", f"{ours / peer:.2f}"])
    print(f"gym.make + random actions, median of {args.repeats} x {args.steps:,} steps")
    print(format_table(["environment", "steps/s", "ratio to FrozenLake"], rows))
    return 0
