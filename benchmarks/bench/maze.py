"""``smembed bench maze``: steps/s of the measurement's PointMaze rollouts against plain stepping.

The measurement (:func:`embedding.rollouts.rollout`) copies the adapted env once per start
(``SensorimotorPointMaze-UMaze-v3``: the copies share the MuJoCo model), resets each copy at
its start, asks the policy once per step for every unfinished copy and records poses and motor
vectors. The peer is what MuJoCo allows: gymnasium-robotics' ``PointMaze_UMaze-v3``
(``continuing_task=False``) made with ``gym.make`` and stepped in a plain loop, resetting at each
episode's end, with the same number of steps and pre-drawn random actions. The ratio is the
peer's steps/s over ours; the target (issue 23) is a gap under 1.5x. Rows: the random walk (its
``predict`` is one vectorised draw) and the waypoint oracle (its ``predict`` included).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from smembed.benchmarks.common.tables import markdown_table
from smembed.benchmarks.common.timing import plain_rate, rollout_rate

RECIPE = "SensorimotorPointMaze-UMaze-v3"
PEER = "PointMaze_UMaze-v3"
#: The gap the issue allows between the measurement's rollouts and plain stepping.
TARGET_RATIO = 1.5


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    parser.add_argument(
        "--starts", type=int, default=70, help="rollout starts (70: UMaze's default)"
    )
    parser.add_argument("--repeats", type=int, default=5, help="repeats (the median is reported)")


def rates(policy_name: str, n_starts: int, repeats: int) -> tuple[float, float, int]:
    """Steps/s of the measurement's rollouts and of plain stepping, and the rollouts' steps."""
    import gymnasium as gym

    from smembed.agents.scripted import WaypointOraclePolicy
    from smembed.embedding import recipes  # registers the recipe's id
    from smembed.embedding.protocol import draw_starts
    from smembed.embedding.rollouts import RandomPolicy

    env: Any = gym.make(RECIPE)
    starts = draw_starts(env, n_starts, 0)
    policy: Any = (
        RandomPolicy(env.action_space, seed=0)
        if policy_name == "random walk"
        else WaypointOraclePolicy(env)
    )
    ours, steps = rollout_rate(policy, env, starts, repeats)
    recipes._import_point_maze(PEER)
    plain = plain_rate(gym.make(PEER, continuing_task=False), steps, repeats)
    return ours, plain, steps


def run(args: argparse.Namespace) -> int:
    """Time both rollouts and the plain loop; print the table and the verdict."""
    from smembed.benchmarks.common.errors import UsageError

    if args.starts < 3 or args.repeats < 1:
        raise UsageError(
            f"--starts must be >= 3 and --repeats >= 1; got {args.starts}, {args.repeats}."
        )
    t0 = time.perf_counter()
    rows, worst = [], 0.0
    for name in ("random walk", "waypoint oracle"):
        ours, peer, steps = rates(name, args.starts, args.repeats)
        ratio = peer / ours
        worst = max(worst, ratio)
        rows.append(
            [f"rollout, {name}", f"{steps:,}", f"{ours:,.0f}", f"{peer:,.0f}", f"{ratio:.2f}"]
        )
    print(
        f"{RECIPE}: the measurement's rollouts from {args.starts} starts against "
        f"gym.make({PEER!r}) stepped as often in a plain loop; median of {args.repeats}"
    )
    print(
        markdown_table(
            ["rollout", "steps", "ours steps/s", "plain steps/s", "gap (plain / ours)"],
            rows,
            align=True,
        )
    )
    verdict = "met" if worst < TARGET_RATIO else "MISSED"
    print(f"largest gap {worst:.2f}x; target < {TARGET_RATIO:g}x: {verdict}")
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0
