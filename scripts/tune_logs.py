"""Re-read the committed eye tuning logs (results/tuning-eye/logs/*.table), no run folders.

The logs are what ``scripts/tune_table.py FOLDER --curves`` printed for each tuning run; the run
folders themselves were not kept. ``python scripts/tune_logs.py [LOG...]`` (default: every log)
prints

- ``--cells``: one line per (log, experiment, learner): competent k/n, median first steps to the
  competence threshold, mean wall seconds a trial (the logs' own ``=>`` lines);
- ``--criterion`` (the default): per eye world, pooled over every log, learner and seed, the
  success rate where the normalised score is >= 0.9 and the normalised score where the success
  rate is >= 0.9 (results/tuning-eye/README.md, "The competence criterion").

The q lines are rounded to 2 decimals: a printed 0.90 may be 0.895-0.9. A checkpoint counts as
q >= 0.9 if it is the run's first competent checkpoint (its exact q is on the seed line) or comes
after it with a printed q >= 0.90 (so a printed 0.90 later in a run counts, which may include a
few at 0.895-0.8999). The success rates are over 48 starts and decoded exactly (k / 48), so a
printed 0.90 (43 / 48) is below 0.9.
"""

from __future__ import annotations

import argparse
import re
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

LOGS = Path(__file__).resolve().parent.parent / "results" / "tuning-eye" / "logs"
STARTS = 48
THRESHOLD = 0.9
WORLDS = ("eye/china-16", "eye/china-continuous", "eye/ballistic")

_HEAD = re.compile(r"^(\S+) (\S+) \(quality")
_SEED = re.compile(
    r"seed (\d+): (?:first at\s+(\d+) q ([\d.-]+) success ([\d.]+)|never)"
    r".*\| final q ([\d.-]+) success ([\d.]+) \| best q ([\d.-]+) \|\s+([\d.]+) s"
)
_CELL = re.compile(r"=> competent (\d+)/(\d+), median first steps (\S+), wall ([\d.]+) s")


def parse(path: Path) -> list[dict[str, Any]]:
    """Return the cells of one log: experiment, algo, runs (seed lines and curves), summary."""
    cells: list[dict[str, Any]] = []
    for line in path.read_text().splitlines():
        s = line.strip()
        if m := _HEAD.match(line):
            cells.append({"log": path.stem, "experiment": m[1], "algo": m[2], "runs": []})
        elif m := _SEED.search(s):
            first = None if m[2] is None else (int(m[2]), float(m[3]), float(m[4]))
            cells[-1]["runs"].append({"seed": int(m[1]), "first": first, "wall": float(m[8])})
        elif s.startswith(("q ", "sr ")):
            key, *values = s.split()
            cells[-1]["runs"][-1][key] = [float(v) for v in values]
        elif m := _CELL.search(s):
            cells[-1].update(k=int(m[1]), n=int(m[2]), median=m[3], wall=float(m[4]))
    return cells


def world(experiment: str) -> str:
    """Return the eye world a tuning experiment runs (its name minus the variant's suffix)."""
    for w in WORLDS:
        if experiment == w or experiment.startswith(w + "-"):
            return w
    raise ValueError(f"experiment must name one of {WORLDS}; got {experiment!r}.")


def _high(run: dict[str, Any]) -> list[int]:
    """Return the indices of a run's checkpoints with normalised score >= 0.9 (module docstring)."""
    if run["first"] is None:
        return []
    _, fq, fs = run["first"]
    k = next(
        i
        for i, (q, s) in enumerate(zip(run["q"], run["sr"], strict=True))
        if abs(q - fq) <= 0.0051 and abs(s - fs) <= 0.0051
    )
    return [k] + [i for i in range(k + 1, len(run["q"])) if run["q"][i] >= THRESHOLD]


def _success(printed: float) -> float:
    """Return a success rate over 48 starts from its 2-decimal print."""
    return round(printed * STARTS) / STARTS


def _spread(values: list[float]) -> str:
    """Return 'median (min-max)' of values, '-' if none."""
    if not values:
        return "-"
    return f"{np.median(values):.2f} ({min(values):.2f}-{max(values):.2f})"


def criterion(cells: list[dict[str, Any]]) -> list[str]:
    """Return the criterion table's lines (module docstring), one block per world."""
    by_world: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for c in cells:
        by_world[world(c["experiment"])].extend(dict(r, algo=c["algo"]) for r in c["runs"])
    out = []
    for w in WORLDS:
        runs = by_world[w]
        first_sr = [r["first"][2] for r in runs if r["first"]]
        high = [_success(r["sr"][i]) for r in runs for i in _high(r)]
        ok = [[i for i, s in enumerate(r["sr"]) if _success(s) >= THRESHOLD] for r in runs]
        q_ok = [r["q"][i] for r, idx in zip(runs, ok, strict=True) for i in idx]
        first_ok = [r["q"][idx[0]] for r, idx in zip(runs, ok, strict=True) if idx]
        best = max(_success(v) for r in runs for v in r["sr"])
        out += [
            f"{w}: {len(runs)} runs, {sum(len(r['q']) for r in runs)} checkpoints",
            f"  competent by q >= 0.9: {len(first_sr)} runs; by success >= 0.9: {len(first_ok)}",
            f"  success at the first q >= 0.9: {_spread(first_sr)}",
            f"  success at every q >= 0.9 checkpoint: n {len(high)}, {_spread(high)},"
            f" share with success >= 0.9: {np.mean(np.array(high) >= THRESHOLD):.2f}"
            if high
            else "  no checkpoint with q >= 0.9",
            f"  q at the first success >= 0.9: {_spread(first_ok)}",
            f"  q at every success >= 0.9 checkpoint: n {len(q_ok)}, {_spread(q_ok)},"
            f" share with q >= 0.90 (printed): {np.mean(np.array(q_ok) >= THRESHOLD):.2f}"
            if q_ok
            else "  no checkpoint with success >= 0.9",
            f"  best success of any checkpoint: {best:.3f}",
        ]
        for algo in sorted({r["algo"] for r in runs}):
            mine = [_success(r["sr"][i]) for r in runs if r["algo"] == algo for i in _high(r)]
            out.append(f"    {algo}: success at q >= 0.9, n {len(mine)}, {_spread(mine)}")
    return out


def main() -> None:
    """Print the cells or the criterion table of the logs named (default: every log)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("logs", nargs="*", type=Path)
    p.add_argument("--cells", action="store_true", help="one line per experiment and learner")
    args = p.parse_args()
    cells = [c for f in args.logs or sorted(LOGS.glob("*.table")) for c in parse(f)]
    if args.cells:
        for c in cells:
            first = sorted(r["first"][0] for r in c["runs"] if r["first"])
            print(
                f"{c['log']:14s} {c['experiment']:28s} {c['algo']:6s} {c['k']}/{c['n']}"
                f" median {c['median']:>7s} first {first} wall {c['wall']:.1f} s"
            )
        return
    print("\n".join(criterion(cells)))


if __name__ == "__main__":
    main()
