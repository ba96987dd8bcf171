"""The text formatting both suite reports share: intervals, mean ± sd, provenance lines.

:mod:`~smembed.benchmarks.suite.report` (geometry-v0) and
:mod:`~smembed.benchmarks.suite.leaderboard` (the competence format) both import it, and neither
imports the other's formatting.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def _ci(p: float, lo: float, hi: float) -> str:
    if not math.isfinite(p):
        return "-"
    return f"{p:.3f} [{lo:.3f}, {hi:.3f}]"


def _ms(values: list[float]) -> str:
    v = np.array([x for x in values if math.isfinite(x)])
    if not v.size:
        return "-"
    return f"{v.mean():.3f}" if v.size == 1 else f"{v.mean():.3f} ± {v.std(ddof=1):.3f}"


def provenance(info: dict[str, Any], seeds: Any, model: bool = False) -> list[str]:
    """Return a summary's last lines: the command, its minutes and machine, seeds, versions."""
    from smembed.benchmarks.common.machine import machine, versions

    wall, where = info.get("wall_time"), machine(model=model)
    took = f" ({wall / 60:.0f} min on {where})" if wall else f" (on {where})"
    v = ", ".join(f"{k} {val}" for k, val in versions().items())
    return [
        f"- Command: `{info.get('command') or 'smembed suite run'}`{took}; seeds "
        f"{', '.join(map(str, seeds))}.",
        f"- Versions: {v}.",
    ]


def first_errors(trials: Any) -> dict[str, str]:
    """Algorithm -> the error of its first failed trial (``trials.csv``'s ``error``), one line.

    Both reports show a learner whose trials failed as failed, with this reason.
    """
    out: dict[str, str] = {}
    for t in trials.values():
        if t.get("status") == "failed":
            text = " ".join(str(t.get("error") or "no error recorded").split())
            text = text.replace("|", "/")  # a cell of a markdown table
            out.setdefault(t["algo"], text if len(text) <= 100 else text[:97] + "...")
    return out
