"""Compare the reads of the same trials without and with bridges (``embedding/bridges.py``).

Made for issue 28's last target: Spearman between where a read lands and the geometry read,
|rho| <= 0.15 per level. Run the same selection of a suite without bridges (``BEFORE``, e.g.
``results/suite-v4``) and with them (``AFTER``, ``reading.bridge_steps``), then::

    .venv/bin/python scripts/bridge_effect.py BEFORE AFTER [DENSE]

Only the learner runs both folders hold are compared (matched on experiment, algo and seed).
Per level and domain it prints: the runs that reached the level in both; the median distance
above the level of the point each read is at (``q_hi`` before, where the first snapshot at or
above the level landed; ``q_read`` after, the policy the read is at) and the share within 0.01;
Spearman's rho between that distance and the read, pooled and averaged within (learner,
experiment) cells of 3 or more runs; and how many quality rollouts and embeddings the bridges
cost (``results.csv`` rows with ``bridge_alpha``) against the trials' measurement time. Then,
per level and domain, how far each run's read on every snapshot lies from its read on every
other one (``|read - read_half|``, the same runs read from coarser brackets). With ``DENSE``, a
run of the same trials with denser snapshots (``reading.snapshots``; the same training, so the
same final policy), it prints how far BEFORE's and AFTER's reads lie from DENSE's, split by
whether the two found the level's first crossing at the same place (within 160 timesteps).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from smembed.benchmarks.suite.definition import REFERENCES, load_suite

KEY = ["experiment", "algo", "seed"]


def _rho(x: pd.Series, y: pd.Series) -> float:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or x[ok].nunique() < 2 or y[ok].nunique() < 2:
        return float("nan")
    return float(spearmanr(x[ok], y[ok]).statistic)


def _within(d: pd.DataFrame, over: str, read: str) -> tuple[float, int]:
    rhos = [_rho(g[over], g[read]) for _, g in d.groupby(["experiment", "algo"]) if len(g) >= 3]
    rhos = [r for r in rhos if np.isfinite(r)]
    return (float(np.mean(rhos)) if rhos else float("nan")), len(rhos)


def compare(before: Path, after: Path, measure: str = "graded_error") -> pd.DataFrame:
    """Per level and domain, the two folders' read points and Spearman's rho (module doc)."""
    suite = load_suite(after / "suite.yml")
    a, b = (pd.read_csv(f / "scores.csv") for f in (before, after))
    a, b = (s[~s.algo.isin(REFERENCES)] for s in (a, b))
    both = a.merge(b, on=KEY, suffixes=("_before", "_after")).copy()
    both["domain"] = both.experiment.str.split("/").str[0]
    out = []
    for level in suite.reading.levels:
        value = both.experiment.map(lambda e, n=level: suite.experiments[e].levels[n])
        d = both[both[f"reached_{level}_before"] & both[f"reached_{level}_after"]].copy()
        d["value"] = value[d.index]
        d["over_before"] = d[f"q_hi_{level}_before"] - d.value
        q_read = d.get(f"q_read_{level}", d[f"q_hi_{level}_after"])
        d["over_after"] = q_read.fillna(d[f"q_hi_{level}_after"]) - d.value
        for dom, g in [*d.groupby("domain"), ("all", d)]:
            row = {"level": level, "domain": dom, "runs": len(g)}
            for side in ("before", "after"):
                read = f"score_{measure}_{level}_{side}"
                row[f"median over {side}"] = g[f"over_{side}"].median()
                row[f"within 0.01 {side}"] = float((g[f"over_{side}"] <= 0.01).mean())
                row[f"rho {side}"] = _rho(g[f"over_{side}"], g[read])
                row[f"rho within cells {side}"] = _within(g, f"over_{side}", read)[0]
                row[f"IQM read {side}"] = _iqm(g[read])
            read = f"score_{measure}_{level}_after"  # against where the snapshot landed
            row["rho after (q_hi)"] = _rho(g.over_before, g[read])
            row["rho within cells after (q_hi)"] = _within(g, "over_before", read)[0]
            out.append(row)
    return pd.DataFrame(out)


def _iqm(x: pd.Series) -> float:
    from scipy.stats import trim_mean

    x = x[np.isfinite(x)]
    return float(trim_mean(x, 0.25)) if len(x) else float("nan")


def bridge_cost(after: Path) -> pd.DataFrame:
    """Per domain: the learners' measurement seconds, and the bridges' share of them."""
    r = pd.read_csv(after / "results.csv", low_memory=False)
    t = pd.read_csv(after / "trials.csv")
    t = t[(t.status == "done") & ~t.algo.isin(REFERENCES)]
    r = r[r.trial.isin(t.trial)].copy()
    r["domain"] = r.experiment.str.split("/").str[0]
    r["bridge"] = r.get("bridge_alpha", pd.Series(np.nan, index=r.index)).notna()
    t = t.assign(domain=t.experiment.str.split("/").str[0])
    per = t.groupby("domain")[["wall_time", "eval_time"]].sum()
    br = r[r.bridge].groupby("domain")
    per["bridge rollouts"] = br.size()
    per["bridges embedded"] = br.embedded.sum()
    per["bridge seconds"] = br.eval_time.sum()
    per.loc["all"] = per.sum()
    per["measurement share"] = per.eval_time / per.wall_time
    per["bridges' share of trial time"] = per["bridge seconds"] / per.wall_time
    return per.fillna(0)


def _learners(folder: Path) -> pd.DataFrame:
    s = pd.read_csv(folder / "scores.csv")
    s = s[~s.algo.isin(REFERENCES)].copy()
    s["domain"] = s.experiment.str.split("/").str[0]
    return s


def consistency(folders: dict[str, Path], measure: str = "graded_error") -> pd.DataFrame:
    """Per level and domain: mean ``|read - read_half|`` of each folder's runs."""
    out = []
    for name, folder in folders.items():
        s = _learners(folder)
        levels = [c[len("reached_") :] for c in s.columns if c.startswith("reached_")]
        for level in (lv for lv in levels if not lv.endswith("_half")):
            ok = s[s[f"reached_{level}"].astype(bool) & s[f"reached_{level}_half"].astype(bool)]
            gap = (ok[f"score_{measure}_{level}"] - ok[f"score_{measure}_{level}_half"]).abs()
            for dom, g in [*gap.groupby(ok.domain), ("all", gap)]:
                out.append({"folder": name, "level": level, "domain": dom, "runs": len(g),
                            "mean |read - half|": g.mean(), "median": g.median()})  # fmt: skip
    return pd.DataFrame(out)


def against_dense(
    folders: dict[str, Path], dense: Path, measure: str = "graded_error"
) -> pd.DataFrame:
    """Per level: mean ``|read - dense read|`` of each folder, by where the crossing was found."""
    d = _learners(dense)
    out = []
    for name, folder in folders.items():
        m = _learners(folder).merge(d, on=KEY, suffixes=("", "_dense"))
        for level in ("below", "competence", "full"):
            if f"reached_{level}" not in m:
                continue
            ok = m[m[f"reached_{level}"].astype(bool) & m[f"reached_{level}_dense"].astype(bool)]
            same = (ok[f"steps_{level}"] - ok[f"steps_{level}_dense"]).abs() <= 160
            gap = (ok[f"score_{measure}_{level}"] - ok[f"score_{measure}_{level}_dense"]).abs()
            for where, g in (("same crossing", gap[same]), ("another crossing", gap[~same]),
                             ("all", gap)):  # fmt: skip
                out.append({"folder": name, "level": level, "crossing": where, "runs": len(g),
                            "mean |read - dense read|": g.mean()})  # fmt: skip
    return pd.DataFrame(out)


def main(argv: list[str]) -> int:
    """Print the comparison of BEFORE and AFTER (``argv``); return the exit status."""
    if len(argv) not in (2, 3):
        print("usage: bridge_effect.py BEFORE AFTER [DENSE] (suite run folders)", file=sys.stderr)
        return 2
    before, after, *dense = (Path(p) for p in argv)
    pd.set_option("display.width", 250, "display.max_columns", 30)
    print(compare(before, after).round(3).to_string(index=False))
    print()
    print(bridge_cost(after).round(3).to_string())
    print()
    folders = {"before": before, "after": after}
    print(consistency(folders).round(4).to_string(index=False))
    if dense:
        print()
        print(against_dense(folders, dense[0]).round(4).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
