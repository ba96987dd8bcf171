r"""Every policy of a run near a level, measured: how much one run's geometry varies at one quality.

For issue 28's residual: a read at a level rests on one or two of a run's policies around it
(``results/bridges/README.md``). This script trains suite trials as a suite run would (the
suite's own settings, seeds and starts; training is the same as the suite's), keeps a snapshot
every ``1 / --snapshots`` of the budget, evaluates the quality of **every** snapshot, and embeds
every snapshot whose quality lies within ``--window`` of one of the experiment's levels. The
levels' experiments must score quality on their own scale (SPL or a success rate; not the eye's
normalised score, which needs the references' scores)::

    .venv/bin/python scripts/level_scatter.py results/bridges/scatter.csv \\
        --experiments grid/open grid/four-rooms --algos dqn ppo --seeds 0 1

Each row of the CSV is one snapshot: ``experiment, algo, seed, snapshot, timesteps, quality`` and,
for the embedded ones, ``graded_error`` and ``geometry`` (``1 - E / E_random`` with the random
walk's error on the same starts from ``--random``, a suite run folder of the same suite). The
summary it prints: per level, the runs' policies within 0.02 of the level, the spread of their
geometry within a run (its median standard deviation), and how far the suite's read of the run
lies from the mean of those policies.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from smembed.benchmarks.suite.definition import load_suite
from smembed.benchmarks.suite.fingerprint import spec_of


def _run(spec, window: float, e_random: float) -> list[dict]:
    """Train one trial; return a row per snapshot (the near-level ones embedded)."""
    from smembed.benchmarks.suite.trial import _learner_callback
    from smembed.benchmarks.train import TrainConfig, make_envs, make_model, resolve
    from smembed.embedding.pipeline import evaluate, policy_quality
    from smembed.embedding.reading import quality_row
    from smembed.embedding.rollouts import rollout
    from smembed.embedding.writers import RowWriter

    exp = spec.experiment
    config = TrainConfig.quiet(
        algo=spec.algo, env=exp.env, n_timesteps=spec.budget, seed=spec.seed,
        env_kwargs=dict(exp.env_kwargs), hyperparams=dict(exp.hyperparams.get(spec.algo, {})),
        n_eval_starts=exp.starts, num_threads=1,
    )  # fmt: skip
    s = resolve(config)
    train_env, eval_env = make_envs(s)
    model = make_model(s, train_env)
    cb = _learner_callback(spec, s, eval_env, RowWriter(lambda row: None))
    cb.setup(model)
    model.learn(s.n_timesteps, callback=cb)
    kw, rows = cb.eval_kwargs, []
    for snap in cb.snapshots:
        cb._activate(snap)
        trajs = rollout(
            model, eval_env, cb.starts, n_samples=kw["n_samples"],
            deterministic=kw["deterministic"], max_steps=kw["max_steps"], seed=kw["seed"],
        )  # fmt: skip
        q = cb._quality_value(
            quality_row(snap.index, snap.timesteps, policy_quality(trajs, eval_env), 0)
        )
        row = {"experiment": exp.id, "algo": spec.algo, "seed": spec.seed,
               "snapshot": snap.index, "timesteps": snap.timesteps, "quality": q}  # fmt: skip
        if any(abs(q - v) <= window for v in exp.levels.values()):
            report = evaluate(model, eval_env, cb.starts, trajectories=trajs, **kw)
            e = report.measures["graded_error"]
            row.update(graded_error=e, geometry=1 - e / e_random)
        rows.append(row)
    train_env.close()
    eval_env.close()
    return rows


def _random_errors(folder: Path) -> dict[tuple[str, int], float]:
    r = pd.read_csv(folder / "results.csv", low_memory=False)
    r = r[r.algo == "random"]
    return {
        (e, int(s)): float(g) for e, s, g in zip(r.experiment, r.seed, r.graded_error, strict=True)
    }


def summary(rows: pd.DataFrame, suite, reads: pd.DataFrame | None) -> pd.DataFrame:
    """Per level and learner: policies near the level, their spread within a run, the read's gap."""
    out = []
    for name in suite.reading.levels:
        for algo, g in rows.groupby("algo"):
            sds, counts, gaps = [], [], []
            for (e, seed), run in g.groupby(["experiment", "seed"]):
                level = suite.experiments[e].levels[name]
                near = run[(run.quality - level).abs() <= 0.02].geometry.dropna()
                counts.append(len(near))
                if len(near) >= 2:
                    sds.append(near.std())
                if reads is not None and len(near):
                    hit = reads[
                        (reads.experiment == e) & (reads.algo == algo) & (reads.seed == seed)
                    ]
                    if len(hit) and hit[f"reached_{name}"].iloc[0]:
                        gaps.append(abs(hit[f"score_graded_error_{name}"].iloc[0] - near.mean()))
            out.append({
                "level": name, "algo": algo, "runs": g.groupby(["experiment", "seed"]).ngroups,
                "median policies within 0.02": float(np.median(counts)),
                "median sd within a run": float(np.median(sds)) if sds else np.nan,
                "mean |suite read - their mean|": float(np.mean(gaps)) if gaps else np.nan,
            })  # fmt: skip
    return pd.DataFrame(out)


def main(argv: list[str]) -> int:
    """Run the trials of ``argv``, write the CSV, print the summary; return the exit status."""
    p = argparse.ArgumentParser(prog="level_scatter.py", description=__doc__.split("\n")[0])
    p.add_argument("out", type=Path, help="the CSV to write (must not exist)")
    p.add_argument("--suite", default="results/suite-v4/suite.yml")
    p.add_argument("--random", type=Path, default=Path("results/suite-v4"),
                   help="a run folder of the suite: its random errors, its reads")  # fmt: skip
    p.add_argument("--experiments", nargs="+", required=True)
    p.add_argument("--algos", nargs="+", required=True)
    p.add_argument("--seeds", nargs="+", type=int, default=[0])
    p.add_argument("--snapshots", type=int, default=400)
    p.add_argument("--window", type=float, default=0.05)
    a = p.parse_args(argv)
    if a.out.exists():
        p.error(f"out: {a.out} exists; give a new path (nothing is overwritten)")
    if a.snapshots < 2 or not 0 < a.window < 1:
        p.error(f"--snapshots must be >= 2 and --window in (0, 1); got {a.snapshots}, {a.window}")
    suite = load_suite(a.suite)
    unknown = [e for e in a.experiments if e not in suite.experiments]
    if unknown:
        p.error(f"--experiments: {unknown[0]!r} is not an experiment of {a.suite}")
    reading = dataclasses.replace(
        suite.reading, snapshots=a.snapshots, coarse=max(1, a.snapshots // 10)
    )
    e_random = _random_errors(a.random)
    rows, t0 = [], time.perf_counter()
    for e in a.experiments:
        for algo in a.algos:
            for seed in a.seeds:
                spec = dataclasses.replace(spec_of(suite, e, algo, seed, 1.0), reading=reading)
                rows += _run(spec, a.window, e_random[(e, seed)])
                print(f"{e} {algo} {seed}: {time.perf_counter() - t0:.0f} s", flush=True)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    with a.out.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=[*rows[0].keys(), "graded_error", "geometry"],
                           extrasaction="ignore")  # fmt: skip
        w.writeheader()
        w.writerows(rows)
    reads = pd.read_csv(a.random / "scores.csv") if (a.random / "scores.csv").exists() else None
    pd.set_option("display.width", 200)
    print(summary(pd.DataFrame(rows), suite, reads).round(3).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
