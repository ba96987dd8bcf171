"""``smembed bench cold``: what a fresh install's first ``smembed train`` pays for the DTW kernels.

Each run is ``smembed train`` (default: LSPI on GridWorld-v0, or ``--algo``/``--env``) in a fresh
process, with ``NUMBA_CACHE_DIR`` pointing to a new temporary folder (an empty numba cache, as on a
fresh install: **cold**) or to the folder a previous run filled (**warm**). From the run's
``embedding.csv`` it reads the first checkpoint's ``eval_time`` and from its last line the wall
time of the run. Four settings, ``repeats`` times each, interleaved:

- ``ours, cold``: the default, where small all-pairs work runs in numpy until another process
  has put the compiled kernel in the cache (:func:`embedding.dtw.compiled_ready`);
- ``ours, warm``: the same with the cache filled;
- ``compiled only, cold`` and ``compiled only, warm``: ``embedding.dtw.NUMPY_BELOW = 0`` (every
  call uses the compiled kernel, waiting for it if need be): what a fresh install paid before.

The first checkpoint's *extra cost* of a cold start is its ``eval_time`` minus that of
``compiled only, warm`` (medians), for ours and for compiled only.
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: The target (declared before any run): the first checkpoint's extra cost, cold, in seconds.
TARGET_EXTRA_S = 1.5

SETTINGS = {
    "ours cold": "ours, cold",
    "ours warm": "ours, warm",
    "compiled cold": "compiled only, cold",
    "compiled warm": "compiled only, warm",
}

_CHILD = """
import sys
from smembed.embedding import dtw
if sys.argv[1] == "compiled":
    dtw.NUMPY_BELOW = 0
from smembed.benchmarks.cli import main
sys.exit(main(["train", *sys.argv[2:]]))
"""


@dataclass
class Config:
    """Settings of the cold-start benchmark."""

    #: algorithm and env of ``smembed train``
    algo: str = "lspi"
    env: str = "GridWorld-v0"
    #: runs per setting (the median is reported)
    repeats: int = 3


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    d = Config()
    parser.add_argument("--algo", default=d.algo, help="algorithm of smembed train")
    parser.add_argument("--env", default=d.env, help="env of smembed train")
    parser.add_argument("--repeats", type=int, default=d.repeats, help="runs per setting")


def _train(mode: str, cache: Path, config: Config) -> dict[str, float]:
    """Run ``smembed train`` in a fresh process: its first checkpoint's time and wall time."""
    with tempfile.TemporaryDirectory() as logs:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
        args = ["--algo", config.algo, "--env", config.env, "-f", logs, "-tb", logs + "/tb"]
        out = subprocess.run(
            [sys.executable, "-c", _CHILD, mode, *args],
            capture_output=True,
            text=True,
            env=env,
            check=False,
        )
        if out.returncode != 0:
            raise RuntimeError(f"smembed train failed:\n{out.stderr[-2000:]}")
        csv_path = next(Path(logs).rglob("embedding.csv"))
        with open(csv_path, newline="") as f:
            first = next(csv.DictReader(f))
    done = re.search(r"done in ([0-9.]+) s", out.stdout)
    return {
        "first_checkpoint_s": float(first["eval_time"]),
        "run_s": float(done.group(1)) if done else float("nan"),
    }


def main(config: Config) -> dict[str, Any]:
    """Run the four settings ``config.repeats`` times, interleaved; return the medians."""
    if config.repeats < 1:
        raise ValueError(f"repeats must be >= 1; got {config.repeats}.")
    runs: dict[str, list[dict[str, float]]] = {k: [] for k in SETTINGS}
    for _ in range(config.repeats):
        for mode in ("ours", "compiled"):
            with tempfile.TemporaryDirectory() as cache:
                runs[f"{mode} cold"].append(_train(mode, Path(cache), config))
                runs[f"{mode} warm"].append(_train(mode, Path(cache), config))
    out: dict[str, Any] = {}
    for name, rs in runs.items():
        out[name] = {k: statistics.median(r[k] for r in rs) for k in rs[0]}
    warm = out["compiled warm"]["first_checkpoint_s"]
    out["extra_s"] = out["ours cold"]["first_checkpoint_s"] - warm
    out["compiled_extra_s"] = out["compiled cold"]["first_checkpoint_s"] - warm
    return out


def print_result(config: Config, result: dict[str, Any]) -> None:
    """Print :func:`main`'s ``result``: the machine, the settings' table and the verdict."""
    from smembed.benchmarks.common.machine import machine
    from smembed.benchmarks.common.tables import markdown_table

    print(
        f"machine: {machine()}; smembed train --algo {config.algo} --env {config.env}, fresh "
        f"process per run, median of {config.repeats}; cold = empty NUMBA_CACHE_DIR"
    )
    rows = []
    for name, label in SETTINGS.items():
        r = result[name]
        rows.append([label, f"{r['first_checkpoint_s']:.3f}", f"{r['run_s']:.1f}"])
    print(markdown_table(["setting", "first checkpoint s", "run s"], rows, align=True))
    verdict = "yes" if result["extra_s"] < TARGET_EXTRA_S else "NO"
    ratio = (
        f"{result['compiled_extra_s'] / result['extra_s']:.1f}" if result["extra_s"] > 0.01 else "-"
    )
    print(
        "first checkpoint's extra cost of a cold start (minus compiled only, warm): ours "
        f"{result['extra_s']:.3f} s, compiled only "
        f"{result['compiled_extra_s']:.3f} s (ratio {ratio}); under {TARGET_EXTRA_S} s: "
        f"{verdict}"
    )


def run(args: argparse.Namespace) -> int:
    """Run :func:`main` on the flags and print the table."""
    from smembed.benchmarks.common.errors import UsageError

    config = Config(algo=args.algo, env=args.env, repeats=args.repeats)
    try:
        result = main(config)
    except ValueError as e:
        raise UsageError(str(e)) from e
    print_result(config, result)
    return 0
