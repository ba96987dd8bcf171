"""``smembed demo``: render a GridWorld layout and a random rollout (text and a PNG)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this command's flags."""
    parser.add_argument("--layout", default="barrier", help="a named layout (default: barrier)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the start and the actions")
    parser.add_argument("--steps", type=int, default=50, help="length of the random rollout")
    parser.add_argument(
        "-o", "--output", default="results/demo/gridworld.png", help="where to write the PNG"
    )


def run(args: argparse.Namespace) -> int:
    """Render the layout, roll out random actions, draw the path, write the PNG."""
    import cv2
    import gymnasium as gym
    import numpy as np

    from envs import GridWorldEnv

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
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), frame[..., ::-1])
    status = "reached the goal" if info["is_success"] else "did not reach the goal"
    print(f"random rollout: {len(poses) - 1} steps, {status}; picture written to {out}")
    return 0
