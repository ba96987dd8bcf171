"""``smembed bench suite``: the same suite trials on 1 and on 2 concurrent Ray workers.

One Ray instance on this machine (2 CPUs) runs a fixed set of trials (by default the shipped
suite's ``grid/open`` with LSPI and A2C, 2 seeds, budgets x 0.25, and the two references: 8
trials) twice into temporary folders, first one trial at a time, then two at a time, after a
warm-up round that starts both workers (imports, numba's DTW). Reported: the wall time of each
pass and their ratio (the speedup; target >= 1.6x on 2 cores), and Ray's overhead per trial,
the time from submitting a trial to having its result minus the time the trial spent in its
worker (target < 5 % of a trial's time; median over the trials of both passes).

On a shared machine the figures are noisy (other processes take the second core): the load
average is printed beside them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    a = parser.add_argument
    a("--suite", default=None, help="suite file (default: the newest shipped geometry-v*.yml)")
    a("--experiments", nargs="+", default=["grid/open"], help="experiments (default grid/open)")
    a("--algos", nargs="+", default=["lspi", "a2c"], help="learners (default lspi a2c)")
    a("--seeds", type=int, default=2, help="seeds (default 2)")
    a("--scale", type=float, default=0.25, help="budget scale (default 0.25)")


def main(args: argparse.Namespace) -> dict[str, float]:
    """Run both passes; return their wall times, the speedup and the overhead figures."""
    import ray

    from smembed.benchmarks.suite.definition import load_suite, scaled
    from smembed.benchmarks.suite.runner import RunConfig, read_trials, run_suite

    suite = load_suite(args.suite)
    suite = scaled(suite, quick_budget_scale=float(args.scale))
    if not ray.is_initialized():
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)

    def config(out: Path, k: int, algorithms: list[str], seeds: int) -> RunConfig:
        return RunConfig(
            suite=suite,
            output=out,
            experiments=list(args.experiments),
            algorithms=algorithms,
            seeds=seeds,
            max_concurrent=k,
            progress=False,
            quick=True,
        )

    with tempfile.TemporaryDirectory(prefix="smembed-bench-suite-") as tmp:
        root = Path(tmp)
        run_suite(config(root / "warmup", 2, ["a2c"], 1))
        walls, shares, overheads = {}, [], []
        for k in (1, 2):
            out = root / f"workers-{k}"
            t0 = time.perf_counter()
            run_suite(config(out, k, list(args.algos), args.seeds))
            walls[k] = time.perf_counter() - t0
            for t in read_trials(out).values():
                if t["status"] == "done" and t.get("driver_time"):
                    d, w = float(t["driver_time"]), float(t["task_time"])
                    overheads.append(d - w)
                    shares.append((d - w) / d)
        n = len(read_trials(root / "workers-1"))
    return {
        "trials": float(n),
        "wall_1": walls[1],
        "wall_2": walls[2],
        "speedup": walls[1] / walls[2],
        "overhead_s": statistics.median(overheads),
        "overhead_share": statistics.median(shares),
    }


def format_result(r: dict[str, float], args: argparse.Namespace) -> str:
    """Return what ``smembed bench suite`` prints for the figures ``r`` of :func:`main`."""
    from smembed.benchmarks.common.tables import markdown_table

    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    table = markdown_table(
        ["workers", "wall time (s)", "speedup"],
        [
            ["1 (peer)", f"{r['wall_1']:.1f}", "1.00x"],
            ["2", f"{r['wall_2']:.1f}", f"{r['speedup']:.2f}x (target >= 1.6x)"],
        ],
        align=True,
    )
    return (
        f"{int(r['trials'])} trials ({' '.join(args.experiments)} x {' '.join(args.algos)} + "
        f"references, {args.seeds} seeds, budgets x {args.scale:g}); load average {load}\n"
        f"{table}\n"
        f"Ray overhead per trial: median {r['overhead_s']:.3f} s, "
        f"{100 * r['overhead_share']:.1f} % of a trial's time (target < 5 %)"
    )


def run(args: argparse.Namespace) -> int:
    """Run both passes and print the figures."""
    print(format_result(main(args), args))
    return 0
