"""``smembed demo``: render an environment (text and a PNG).

GridWorld-v0 (default): a layout and a random rollout. RovingEye-v0: the image with the regions
of attraction tinted, the goal, and gradient and oracle trajectories from a few evaluation starts.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table

DEFAULT_OUTPUT = {
    "GridWorld-v0": "results/demo/gridworld.png",
    "RovingEye-v0": "results/demo/roving_eye.png",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this command's flags."""
    parser.add_argument(
        "--env", default="GridWorld-v0", choices=sorted(DEFAULT_OUTPUT), help="environment to draw"
    )
    parser.add_argument("--layout", default="barrier", help="GridWorld layout (default: barrier)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the starts and the actions")
    parser.add_argument("--steps", type=int, default=50, help="GridWorld: random rollout length")
    parser.add_argument(
        "--starts", type=int, default=4, help="RovingEye: trajectories from this many starts"
    )
    parser.add_argument(
        "--scores",
        type=int,
        default=0,
        metavar="N",
        help="RovingEye: also print the mean score of every scripted policy over N starts",
    )
    parser.add_argument(
        "-o", "--output", default=None, help="PNG to write (default: results/demo/<env>.png)"
    )


def run(args: argparse.Namespace) -> int:
    """Draw the chosen environment and write the PNG."""
    out = Path(args.output or DEFAULT_OUTPUT[args.env])
    out.parent.mkdir(parents=True, exist_ok=True)
    if args.env == "RovingEye-v0":
        return _roving_eye(args, out)
    return _grid_world(args, out)


def _grid_world(args: argparse.Namespace, out: Path) -> int:
    import cv2
    import gymnasium as gym

    from smembed.envs import GridWorldEnv

    env = gym.make("GridWorld-v0", layout=args.layout, render_mode="rgb_array")
    ansi = GridWorldEnv(layout=args.layout, render_mode="ansi")
    _, info = env.reset(seed=args.seed)
    env.action_space.seed(args.seed)
    ansi.reset(options={"start": info["pose"]})
    print(f"layout {args.layout!r}, start {tuple(int(v) for v in info['pose'])} (A), goal G:")
    print(ansi.render())
    poses = [info["pose"]]
    for _ in range(args.steps):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        poses.append(info["pose"])
        if terminated or truncated:
            break
    frame = np.ascontiguousarray(env.render())
    k = ansi.cell_size
    pts = (np.array(poses)[:, ::-1] * k + k // 2).astype(np.int32)
    cv2.polylines(frame, [pts.reshape(-1, 1, 2)], False, (40, 90, 220), 2, lineType=cv2.LINE_AA)
    cv2.imwrite(str(out), frame[..., ::-1])
    status = "reached the goal" if info["is_success"] else "did not reach the goal"
    print(f"random rollout: {len(poses) - 1} steps, {status}; picture written to {out}")
    return 0


def _xy(p: Any) -> str:
    """Format an ``(x, y)`` pair."""
    return f"({p[0]:.0f}, {p[1]:.0f})"


def _roving_eye(args: argparse.Namespace, out: Path) -> int:
    import cv2
    import gymnasium as gym

    from smembed.agents import GradientPolicy, HandCodedOraclePolicy
    from smembed.embedding import rollout
    from smembed.embedding.protocol import draw_starts
    from smembed.envs import PoseObservation, RovingEyeEnv

    env = gym.make("RovingEye-v0", render_mode="rgb_array")
    base = env.unwrapped
    assert isinstance(base, RovingEyeEnv)
    h, w = base.image.shape
    sizes = base.region_sizes
    print(
        f"image {w} x {h}, eye {base.eye_size} x {base.eye_size}, {len(base.goals)} goals; "
        f"largest region {sizes[0]:,} pixels, goal at (x, y) = {_xy(base.goal)}, "
        f"next regions {', '.join(f'{s:,}' for s in sizes[1:4])}"
    )
    ys, xs = np.nonzero(base.region_map == base.goal_index)
    reach = base.reach_steps()
    print(
        f"largest region: x {xs.min()}..{xs.max()}, y {ys.min()}..{ys.max()}; the gradient "
        f"policy reaches the goal from {np.mean(reach > 0):.1%} of its {len(reach):,} pixels "
        f"farther than goal_radius (in at most {reach.max()} moves); evaluation starts: "
        f"{base.eval_starts}"
    )
    starts = draw_starts(env, args.starts, args.seed)
    k = base.render_scale
    _, _ = env.reset(options={"start": starts[np.argmax(base.distances_to_goal(starts))]})
    frame = np.ascontiguousarray(env.render())
    policies: list[tuple[str, Any, gym.Env[Any, Any], tuple[int, int, int]]] = [
        ("gradient", GradientPolicy(env), env, (60, 110, 255)),
        ("oracle", HandCodedOraclePolicy(env), PoseObservation(env), (255, 210, 40)),
    ]
    for name, policy, view, colour in policies:
        paths = rollout(policy, view, starts, deterministic=False, seed=args.seed)
        for i, start in enumerate(starts):
            pts = np.rint((paths.poses[i][0] + 0.5) * k).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(frame, [pts], False, colour, max(1, k // 2), lineType=cv2.LINE_AA)
            status = "reached the goal" if paths.reached[i, 0] else "did not reach the goal"
            print(
                f"{name:>8} from {_xy(start)}: {paths.lengths[i, 0]} moves, "
                f"score {paths.scores[i, 0]:.3f}, {status}"
            )
    cv2.imwrite(str(out), frame[..., ::-1])
    print(
        f"picture written to {out} (red: the largest region, green: its goal, blue: gradient, "
        "yellow: oracle, red square: the eye at the farthest start)"
    )
    if args.scores:
        _score_table(args.scores, args.seed)
    return 0


def _score_table(n: int, seed: int) -> None:
    """Mean score of every scripted policy over ``n`` evaluation starts of the default image."""
    import gymnasium as gym

    from smembed.agents import (
        BallisticPolicy,
        EpsilonGradientPolicy,
        GradientPolicy,
        HandCodedOraclePolicy,
    )
    from smembed.embedding import RandomPolicy, rollout
    from smembed.envs import PoseObservation

    eye, jump = gym.make("RovingEye-v0"), gym.make("RovingEyeBallistic-v0")
    base: Any = eye.unwrapped
    rng = np.random.default_rng(seed)
    both = rng.permutation(base.evaluation_starts(n=2 * n, rng=rng))  # distinct poses
    starts, train = both[:n], both[n:]  # the ballistic policy is fit on the other half
    eps = EpsilonGradientPolicy(eye, seed=seed)

    def run(view: Any, policy: Any, best_of: int = 1) -> tuple[Any, Any, Any]:
        paths = rollout(policy, view, starts, n_samples=best_of, deterministic=False, seed=seed)
        best = paths.best()  # the highest-scoring sample of each start
        return best.scores[:, 0], best.lengths[:, 0], best.reached[:, 0]

    cases = [
        (
            "random",
            "RovingEye-v0",
            run(eye, RandomPolicy(eye.action_space, seed, eye.observation_space)),
        ),
        ("gradient", "RovingEye-v0", run(eye, GradientPolicy(eye))),
        (f"epsilon-gradient ({eps.epsilon}), best of 10", "RovingEye-v0", run(eye, eps, 10)),
        (
            "hand-coded oracle",
            "RovingEye-v0",
            run(PoseObservation(eye), HandCodedOraclePolicy(eye)),
        ),
        (
            "random jump",
            "RovingEyeBallistic-v0",
            run(jump, RandomPolicy(jump.action_space, seed, jump.observation_space)),
        ),
        (
            f"ballistic (fit on {n} other starts)",
            "RovingEyeBallistic-v0",
            run(jump, BallisticPolicy(jump, seed=seed).fit(train)),
        ),
    ]
    rows = [
        [name, env_id, f"{sc.mean():.3f}", f"{t.mean():.1f}", f"{ok.mean():.0%}"]
        for name, env_id, (sc, t, ok) in cases
    ]
    print(f"\nscores over {n} evaluation starts of the largest region (seed {seed})")
    print(
        markdown_table(["policy", "env", "mean score", "mean moves", "success"], rows, align=True)
    )
