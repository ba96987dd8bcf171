"""Training speed of a learner on an env: steps per second, without the embedding.

A throwaway of the fourth wave's eye and maze tuning (results/tuning-eye/, results/tuning-maze/):
``python scripts/tune_speed.py ALGO ENV N '{"key": value, ...}' ['{"action_type": "continuous"}']``
builds the model exactly as ``smembed train`` and the suite do (:func:`benchmarks.train.prepare`
with the hyperparameter file's entry, the JSON's keys overriding it; ``policy_kwargs`` may be a
string in the files' own ``dict(...)`` style, so ``PooledEyeExtractor`` can be named), one torch
thread, and times ``model.learn(N)`` with the embedding callback left out. Prints one line: the
settings, the seconds, the steps per second and the gradient steps made (off-policy learners).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from typing import Any

from smembed.benchmarks.train import TrainConfig, prepare
from smembed.benchmarks.train.literal import parse_value


def main(algo: str, env: str, n: int, hyper: dict[str, Any], env_kwargs: dict[str, Any]) -> str:
    """Train ``n`` steps; return the timing line."""
    import torch

    torch.set_num_threads(1)
    hp = {k: parse_value(v, k) if k == "policy_kwargs" else v for k, v in hyper.items()}
    with tempfile.TemporaryDirectory() as tmp:
        config = TrainConfig(
            algo=algo,
            env=env,
            n_timesteps=n,
            seed=0,
            env_kwargs=env_kwargs,
            hyperparams=hp,
            tensorboard_log=None,
            log_folder=tmp,
            figures=False,
            num_threads=1,
            verbose=0,
            n_eval_starts=4,
        )
        run = prepare(config)
        t0 = time.perf_counter()
        run.model.learn(n)
        dt = time.perf_counter() - t0
    updates = getattr(run.model, "_n_updates", "")
    return f"{algo} {env} {hyper} {env_kwargs}: {dt:.1f} s, {n / dt:.0f} steps/s, updates {updates}"


if __name__ == "__main__":
    kw = json.loads(sys.argv[5]) if len(sys.argv) > 5 else {}
    print(main(sys.argv[1], sys.argv[2], int(sys.argv[3]), json.loads(sys.argv[4]), kw), flush=True)
