"""``smembed bench env``: environment steps per second against FrozenLake-v1, in the same run.

Every environment is made with ``gym.make`` (so with gymnasium's default wrappers) and stepped
with random actions from its own seeded action space, resetting on episode end; FrozenLake-v1
(``is_slippery=False``) is measured in the same process, and the ratio is ours / FrozenLake's.
The actions are drawn before the clock starts: ``Box.sample`` alone costs about 20 us, more
than a RovingEye step, and would measure gymnasium's sampler instead of the environment.

It also times RovingEye's perceptual goals on the default image (load the photograph; filters,
ascent, goals and regions; the gradient rollouts that check the default evaluation starts),
without the cache that normally makes them a one-off per process.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table
from smembed.benchmarks.common.timing import median_time, plain_rate

#: (label, env id, kwargs) of every environment the benchmark measures. Later envs add rows.
CASES: list[tuple[str, str, dict[str, Any]]] = [
    ("GridWorld-v0 open", "GridWorld-v0", {"layout": "open"}),
    (
        "GridWorld-v0 four-rooms, 8 actions",
        "GridWorld-v0",
        {"layout": "four-rooms", "n_actions": 8},
    ),
    ("RovingEye-v0 discrete16", "RovingEye-v0", {}),
    ("RovingEye-v0 continuous", "RovingEye-v0", {"action_type": "continuous"}),
    ("RovingEyeBallistic-v0 (a reset per step)", "RovingEyeBallistic-v0", {}),
]
PEER = ("FrozenLake-v1", "FrozenLake-v1", {"is_slippery": False})
#: Target for the goals and regions of the default image (issue: under 2 s on 2 cores).
GOALS_TARGET_S = 2.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    parser.add_argument("--steps", type=int, default=100_000, help="steps per repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats (the median is reported)")
    parser.add_argument(
        "--no-goals", action="store_true", help="skip the timing of RovingEye's goal computation"
    )


def steps_per_second(env_id: str, kwargs: dict[str, Any], steps: int, repeats: int) -> float:
    """Median steps/s of ``gym.make(env_id, **kwargs)`` under pre-drawn random actions."""
    import gymnasium as gym

    from smembed import envs  # noqa: F401  (registers our ids)

    env = gym.make(env_id, **kwargs)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    rate = plain_rate(env, steps, repeats, actions)
    env.close()
    return rate


def goal_timings(repeats: int) -> list[tuple[str, float]]:
    """Seconds of each stage of RovingEye's goal computation on the default image (uncached)."""
    from smembed.envs.roving_eye import RovingEyeEnv, default_image, gradient_rollout
    from smembed.envs.saliency import compute_scene

    env = RovingEyeEnv()  # warms the imports up; its scene is not reused below
    image = default_image()
    eye, sigma, merge = env.eye_size, env.scene.sigma, env.scene.merge_radius
    load = median_time(default_image, repeats=repeats, warmup=1)
    scene = median_time(lambda: compute_scene(image, eye, sigma, merge), repeats=repeats, warmup=1)
    pixels = env.start_candidates
    # what the default evaluation_starts() runs: rollouts from 200 random region pixels
    sample = pixels[np.random.default_rng(0).permutation(len(pixels))[:200]]
    rollouts = median_time(
        lambda: gradient_rollout(
            env.scene, sample, env.step_size, env.goal, env.goal_radius, env.max_steps
        ),
        repeats=repeats,
        warmup=1,
    )
    return [
        ("load the photograph (china.jpg, half size)", load),
        ("filters + ascent + goals + regions", scene),
        ("evaluation starts: gradient rollouts from 200 region pixels", rollouts),
    ]


def run(args: argparse.Namespace) -> int:
    """Measure every case and the peer; print a table with the ratios, then the goal timings."""
    from smembed.benchmarks.common.errors import UsageError

    if args.steps < 1 or args.repeats < 1:
        raise UsageError(f"--steps and --repeats must be >= 1; got {args.steps}, {args.repeats}.")
    peer = steps_per_second(PEER[1], PEER[2], args.steps, args.repeats)
    rows = [[PEER[0] + " (peer)", f"{peer:,.0f}", "1.00"]]
    for label, env_id, kwargs in CASES:
        ours = steps_per_second(env_id, kwargs, args.steps, args.repeats)
        rows.append([label, f"{ours:,.0f}", f"{ours / peer:.2f}"])
    print(f"gym.make + random actions, median of {args.repeats} x {args.steps:,} steps")
    print(markdown_table(["environment", "steps/s", "ratio to FrozenLake"], rows, align=True))
    if not args.no_goals:
        stages = goal_timings(args.repeats)
        print(f"\nRovingEye-v0 goals on the default image (median of up to {args.repeats} runs)")
        print(
            markdown_table(["stage", "seconds"], [[s, f"{t:.3f}"] for s, t in stages], align=True)
        )
        total = stages[0][1] + stages[1][1]
        verdict = "met" if total < GOALS_TARGET_S else "MISSED"
        print(
            f"goals + regions (load + compute): {total:.3f} s; target < {GOALS_TARGET_S:g} s: "
            f"{verdict}"
        )
    return 0
