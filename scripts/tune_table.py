"""Read tuning runs of the geometry suite: competence per trial, with the report's own code.

A throwaway of the fourth wave's eye and maze tuning (results/tuning-eye/, results/tuning-maze/),
kept so that their tables can be re-derived: ``python scripts/tune_table.py FOLDER... [--curves]``
(results/tuning-eye/logs/ are its ``--curves`` output; ``--criterion``: see :func:`criterion`).
Per (experiment, learner) of each run folder (made by ``smembed suite run --suite FILE -o
FOLDER``), one line per seed: competent or not, the first competent checkpoint's timesteps, its
quality and success rate, the final and the best quality, the final success rate, and the
trial's wall time (``trials.csv``); then the cell's line: competent k/n, median steps, mean wall
time. Quality and competence come from :func:`benchmarks.suite.scores.competence_table`, the
report's own reading (normalised score on the eye, success rate on the maze). ``--curves`` also
prints the quality and success rate at every checkpoint.
"""

from __future__ import annotations

import argparse
import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import REFERENCES
from smembed.benchmarks.suite.report import _load
from smembed.benchmarks.suite.scores import _quality, competence_table


def _refs(scores: list[dict[str, Any]]) -> dict[tuple[str, int], dict[str, float]]:
    """Return the random walk's and the oracle's mean score per (experiment, seed)."""
    out: dict[tuple[str, int], dict[str, float]] = defaultdict(dict)
    for s in scores:
        if s["algo"] in ("random", "oracle") and s["draw"] == "":
            out[(s["experiment"], s["seed"])][f"{s['algo']}_score"] = s["final_mean_score"]
    return out


def read(folder: Path, curves: bool = False) -> list[str]:
    """Lines of the table of one run folder."""
    suite, results, trials, _ = _load(folder)
    scores = competence_table(results, trials, suite)
    refs = _refs(scores)
    rows: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in results:
        rows[r["trial"]].append(r)
    cells: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for s in scores:
        if s["algo"] not in REFERENCES:
            cells[(s["experiment"], s["algo"])].append(s)
    out = [f"## {folder}"]
    for (exp_id, algo), runs in sorted(cells.items()):
        exp = suite.experiments[exp_id]
        out.append(f"{exp_id} {algo} (quality {exp.quality}, competence {exp.competence})")
        walls, steps = [], []
        for s in sorted(runs, key=lambda s: s["seed"]):
            tid = f"{exp_id}|{algo}|{s['seed']}"
            ref = refs.get((exp_id, s["seed"]), {})
            trs = sorted(rows[tid], key=lambda r: int(r["checkpoint"]))
            q = [_quality(r, exp.quality, ref) for r in trs]
            sr = [float(r["success_rate"]) for r in trs]
            wall = float(trials[tid]["wall_time"])
            walls.append(wall)
            k = s["competence_checkpoint"]
            at = (
                f"first at {int(s['steps_to_competence']):6d} q {q[k]:.3f} success {sr[k]:.3f}"
                if s["competent"]
                else f"never {'':27s}"
            )
            if s["competent"]:
                steps.append(s["steps_to_competence"])
            out.append(
                f"  seed {s['seed']}: {at} | final q {q[-1]:.3f} success {sr[-1]:.3f}"
                f" | best q {np.nanmax(q):.3f} | {wall:6.1f} s"
            )
            if curves:
                out.append("    q  " + " ".join(f"{v:.2f}" for v in q))
                out.append("    sr " + " ".join(f"{v:.2f}" for v in sr))
        n_ok = sum(bool(s["competent"]) for s in runs)
        med = f"{np.median(steps):.0f}" if steps else "-"
        mean_wall = float(np.mean(walls)) if walls else math.nan
        out.append(
            f"  => competent {n_ok}/{len(runs)}, median first steps {med},"
            f" wall {mean_wall:.1f} s a trial (sum {sum(walls):.0f} s)"
        )
    return out


def checkpoints(folder: Path) -> list[dict[str, Any]]:
    """Every learner checkpoint of a folder: experiment, algo, seed, steps, q, success, score."""
    suite, results, trials, _ = _load(folder)
    refs = _refs(competence_table(results, trials, suite))
    out = []
    for r in results:
        if r["algo"] in REFERENCES or trials[r["trial"]]["status"] != "done":
            continue
        exp = suite.experiments[r["experiment"]]
        ref = refs.get((r["experiment"], int(r["seed"])), {})
        out.append(
            {
                "experiment": r["experiment"],
                "algo": r["algo"],
                "seed": int(r["seed"]),
                "checkpoint": int(r["checkpoint"]),
                "steps": int(float(r["timesteps"])),
                "q": _quality(r, exp.quality, ref),
                "success": float(r["success_rate"]),
                "score": float(r["mean_score"]),
                "oracle": ref.get("oracle_score", math.nan),
                "world": _world(exp.env, exp.env_kwargs),
            }
        )
    return out


def _world(env: str, env_kwargs: dict[str, Any]) -> str:
    """Return the world an experiment runs, whatever its name in a tuning file."""
    if "Ballistic" in env:
        return "eye/ballistic"
    if env.startswith("RovingEye"):
        kind = env_kwargs.get("action_type", "discrete16")
        return "eye/china-16" if kind == "discrete16" else "eye/china-continuous"
    return env


def criterion(folders: list[Path], threshold: float = 0.9) -> list[str]:
    """Lines comparing the normalised-score criterion with the success-rate one, per world.

    Pooled over the folders' learner runs (a run: experiment kind, algo, seed): at the first
    checkpoint with q >= threshold, the success rate and the mean score against the oracle's;
    the checkpoints with q >= threshold whose success is below it; at the first checkpoint with
    success >= threshold, its q; and how many runs each criterion calls competent.
    """
    from scipy.stats import spearmanr

    runs: dict[tuple[str, str, str, int], list[dict[str, Any]]] = defaultdict(list)
    for f in folders:
        for c in checkpoints(f):
            runs[(c["world"], str(f), c["algo"] + "|" + c["experiment"], c["seed"])].append(c)
    by_world: dict[str, list[list[dict[str, Any]]]] = defaultdict(list)
    for (world, *_), cs in runs.items():
        by_world[world].append(sorted(cs, key=lambda c: c["checkpoint"]))
    out = []
    for world, rs in sorted(by_world.items()):
        at_q = [next((c for c in r if c["q"] >= threshold), None) for r in rs]
        at_s = [next((c for c in r if c["success"] >= threshold), None) for r in rs]
        qs = [c for c in at_q if c]
        ss = [c for c in at_s if c]
        every = [c for r in rs for c in r]
        high = [c for c in every if c["q"] >= threshold]
        fail = [c for c in high if c["success"] < threshold]
        failed = " ".join(f"{c['success']:.2f}" for c in fail[:12])
        rho = spearmanr([c["q"] for c in every], [c["success"] for c in every])[0]
        earlier = [(a["steps"] - b["steps"]) for a, b in zip(at_q, at_s, strict=True) if a and b]
        out.append(
            f"{world}: {len(rs)} runs, {len(every)} checkpoints; Spearman(q, success) {rho:.2f}"
        )
        if qs:
            sr = [c["success"] for c in qs]
            ratio = np.median([c["score"] / c["oracle"] for c in qs])
            out.append(
                f"  first q >= {threshold}: {len(qs)} runs; success there median"
                f" {np.median(sr):.3f} (min {min(sr):.3f}); mean score / oracle's median"
                f" {ratio:.3f}"
            )
        out.append(
            f"  checkpoints with q >= {threshold}: {len(high)}, of which success < {threshold}:"
            f" {len(fail)} (success {failed})"
        )
        if ss:
            out.append(
                f"  first success >= {threshold}: {len(ss)} runs; q there median"
                f" {np.median([c['q'] for c in ss]):.3f} (min {min(c['q'] for c in ss):.3f});"
                f" steps earlier than the first q >= {threshold}: median"
                f" {np.median(earlier) if earlier else math.nan:.0f} over {len(earlier)} runs"
            )
    return out


def main() -> None:
    """Print the tables of the folders named on the command line."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", type=Path)
    p.add_argument("--curves", action="store_true", help="quality at every checkpoint")
    p.add_argument("--criterion", action="store_true", help="normalised score against success")
    args = p.parse_args()
    if args.criterion:
        print("\n".join(criterion(args.folders)))
        return
    for f in args.folders:
        print("\n".join(read(f, args.curves)))


if __name__ == "__main__":
    main()
