"""Compare two suite run folders of the same trials: the learners' measurement cost, and the rows.

Made for the reuse of the quality search's rollouts by the embedding (``embedding/reading.py``):
run the same selection with the code before and after a change, each into its own folder, then::

    .venv/bin/python scripts/trial_costs.py BEFORE AFTER

It prints, per domain, the learner trials' wall time and measurement time (``trials.csv``'s
``wall_time`` and ``eval_time``; the references are left out: they do not train), and whether
``results.csv`` holds the same rows in both, every column but the timings and the attempt id.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from smembed.benchmarks.suite.definition import REFERENCES

#: Columns of ``results.csv`` that differ between two runs of the same trial by construction.
VOLATILE = ("attempt", "eval_time")


def learner_costs(folder: Path) -> pd.DataFrame:
    """Per domain: the done learner trials' wall and measurement seconds, and the share."""
    t = pd.read_csv(folder / "trials.csv")
    t = t[(t.status == "done") & ~t.algo.isin(REFERENCES)].copy()
    t["domain"] = t.experiment.str.split("/").str[0]
    per = t.groupby("domain")[["wall_time", "eval_time"]].sum()
    per.loc["all"] = per.sum()
    per["share"] = per.eval_time / per.wall_time
    return per


def same_rows(a: Path, b: Path) -> bool:
    """Whether both folders' ``results.csv`` hold the same rows, but for :data:`VOLATILE`."""
    ra, rb = (pd.read_csv(f / "results.csv") for f in (a, b))
    key = [c for c in ("trial", "checkpoint", "draw") if c in ra.columns]
    ra, rb = (
        r.drop(columns=list(VOLATILE)).sort_values(key).reset_index(drop=True) for r in (ra, rb)
    )
    return ra.equals(rb)


def main(argv: list[str]) -> int:
    """Print the two folders' learner costs side by side, and whether their rows agree."""
    if len(argv) != 2 or not all((Path(f) / "trials.csv").is_file() for f in argv):
        print("usage: trial_costs.py BEFORE AFTER (two suite run folders)", file=sys.stderr)
        return 2
    before, after = (learner_costs(Path(f)) for f in argv)
    table = before.add_suffix(" before").join(after.add_suffix(" after"))
    print(table.round(3).to_string())
    print(f"rows the same but for {', '.join(VOLATILE)}: {same_rows(Path(argv[0]), Path(argv[1]))}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
