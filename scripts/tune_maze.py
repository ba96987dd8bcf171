"""Tune SAC or TD3 on a PointMaze recipe: success over 35 fixed starts every ``every`` steps.

A throwaway of the third wave's maze tuning, kept so that results/tuning-maze/ can be re-derived:
``python scripts/tune_maze.py '{"algo": "sac", "seed": 0, "flatten": true, "step_cost": 1.0,
"n_steps": 5, "net_arch": [64, 64], "learning_rate": 0.001, "batch_size": 256,
"learning_starts": 1000, "n": 24000}'``. The JSON's keys beside this script's own (algo, seed,
n, every, her, step_cost, flatten, noise, env, net_arch) are SAC's or TD3's keyword arguments.
Success is the deterministic policy's, from the starts the recipe draws with seed 1000 + seed,
each episode capped at 300 steps (the UMaze's limit). Not the suite's measurement: a quick
learning curve, without the embedding.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC, TD3, HerReplayBuffer
from stable_baselines3.common.noise import NormalActionNoise

from smembed.embedding import recipes  # noqa: F401  (registers the recipes' ids)
from smembed.envs import StepCost


def main(cfg: dict[str, Any]) -> list[float]:
    """Train as ``cfg`` says; print and return the success rate every ``every`` steps."""
    torch.set_num_threads(1)
    algo, seed = cfg.pop("algo"), cfg.pop("seed", 0)
    n, every = cfg.pop("n", 30000), cfg.pop("every", 3000)
    her, cost, flat = cfg.pop("her", False), cfg.pop("step_cost", 0.0), cfg.pop("flatten", False)
    env_id = cfg.pop("env", "SensorimotorPointMaze-UMaze-v3")

    def make() -> Any:
        e = gym.make(env_id)
        e = gym.wrappers.FlattenObservation(e) if flat else e
        return StepCost(e, cost) if cost else e

    plain = gym.make(env_id)
    ev = gym.wrappers.FlattenObservation(plain) if flat else plain
    starts = plain.unwrapped.evaluation_starts(35, np.random.default_rng(1000 + seed))
    kw: dict[str, Any] = {"seed": seed, "verbose": 0}
    if "net_arch" in cfg:
        kw["policy_kwargs"] = {"net_arch": cfg.pop("net_arch")}
    if algo == "td3":
        kw["action_noise"] = NormalActionNoise(np.zeros(2), cfg.pop("noise", 0.3) * np.ones(2))
    if her:
        kw["replay_buffer_class"] = HerReplayBuffer
        kw["replay_buffer_kwargs"] = {"n_sampled_goal": 4, "goal_selection_strategy": "future"}
    policy = "MlpPolicy" if flat else "MultiInputPolicy"
    model = (SAC if algo == "sac" else TD3)(policy, make(), **kw, **cfg)
    t0, out = time.time(), []
    for k in range(n // every):
        model.learn(every, reset_num_timesteps=False)
        ok, steps = 0, 0
        for s in starts:
            obs, _ = ev.reset(options={"start": s})
            for t in range(300):  # noqa: B007  (t counts the steps, read below)
                obs, _, term, trunc, info = ev.step(model.predict(obs, deterministic=True)[0])
                if term or trunc:
                    break
            ok, steps = ok + bool(info.get("success", term)), steps + t + 1
        out.append(ok / len(starts))
        print(
            f"{(k + 1) * every:6d} success {out[-1]:.3f} mean steps {steps / len(starts):6.1f}"
            f"  {time.time() - t0:5.0f}s",
            flush=True,
        )
    return out


if __name__ == "__main__":
    arg = sys.argv[1]
    print("RESULT", json.dumps(arg), main(json.loads(arg)))
