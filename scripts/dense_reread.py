"""Judge a suite run again with some of its learners read from denser snapshots (issue 28).

``DENSE`` is a run of some of ``BASE``'s learner trials with a denser ``reading.snapshots``
(the same seeds, so the same training: its final policies are ``BASE``'s); every learner trial
``DENSE`` holds replaces ``BASE``'s, and the pairs are judged again with ``BASE``'s suite::

    .venv/bin/python scripts/dense_reread.py results/suite-v4 results/bridges/dense-run

It prints, per pair that involves a replaced learner, both verdicts and IQM differences at the
primary level, then how many of all the pairs' verdicts changed. The half re-read (every other
snapshot) shares the coarse evaluations of the full read; a denser grid does not, so it also
tests where an oscillating learner's first crossing of a level is found.
"""

from __future__ import annotations

import sys
from pathlib import Path

from smembed.benchmarks.suite.definition import REFERENCES, load_suite
from smembed.benchmarks.suite.integrity import read_table
from smembed.benchmarks.suite.leaderboard.levels import build_levels
from smembed.benchmarks.suite.reading import level_table
from smembed.benchmarks.suite.results import read_trials


def judged(rows: list, trials: dict, suite, reps: int) -> dict:
    """Return ``(x, y) -> (verdict, IQM difference)`` of every pair at the primary level."""
    lb = build_levels(level_table(rows, trials, suite), trials, suite, reps)
    return {(p["x"], p["y"]): (p["verdict"], p["iqm_difference"]) for p in lb.pairs}


def main(argv: list[str]) -> int:
    """Print BASE's verdicts beside those with DENSE's learners (``argv``); return the status."""
    if len(argv) != 2:
        print("usage: dense_reread.py BASE DENSE (suite run folders)", file=sys.stderr)
        return 2
    base, dense = (Path(p) for p in argv)
    suite = load_suite(base / "suite.yml")
    rows, dense_rows = (read_table(f / "results.csv").rows for f in (base, dense))
    trials, dense_trials = read_trials(base), read_trials(dense)
    swap = {t for t, r in dense_trials.items() if r["algo"] not in REFERENCES and t in trials}
    swapped = {dense_trials[t]["algo"] for t in swap}
    mixed = [r for r in rows if r["trial"] not in swap] + [
        r for r in dense_rows if r["trial"] in swap
    ]
    before = judged(rows, trials, suite, 1000)
    after = judged(mixed, {**trials, **{t: dense_trials[t] for t in swap}}, suite, 1000)
    print(f"{len(swap)} learner trials of {', '.join(sorted(swapped))} read from {dense}")
    for pair, (verdict, diff) in before.items():
        if swapped & set(pair):
            v, d = after[pair]
            print(f"  {pair[0]}-{pair[1]}: {verdict} ({diff:+.3f}) -> {v} ({d:+.3f})")
    changed = sum(before[p][0] != after[p][0] for p in before)
    print(f"verdicts changed: {changed} of {len(before)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
