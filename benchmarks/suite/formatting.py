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
    """Return a summary's last lines: the commands, their times and machines, seeds, versions.

    ``run.json`` records every invocation (:func:`~smembed.benchmarks.suite.folder.invocations`):
    each is a line with its command as given, its start, its own wall time and machine and
    the trials it ran; those carried over from the folder a ``suite add`` copied say so. A
    ``run.json`` from before (one command) gives the one line it always gave. The versions are
    those the invocations recorded (of this report's environment where none did).
    """
    from smembed.benchmarks.common.machine import machine, versions

    seeds_s = ", ".join(map(str, seeds))
    if not isinstance(info.get("invocations"), list):  # one command, from before invocations
        wall, where = info.get("wall_time"), machine(model=model)
        took = f" ({wall / 60:.0f} min on {where})" if wall else f" (on {where})"
        v = ", ".join(f"{k} {val}" for k, val in versions().items())
        return [
            f"- Command: `{info.get('command') or 'smembed suite run'}`{took}; seeds {seeds_s}.",
            f"- Versions: {v}.",
        ]
    invs = [i for i in info["invocations"] if isinstance(i, dict)]
    lines = [f"- Seeds {seeds_s}; {len(invs)} invocation{'s' * (len(invs) != 1)}, each with "
             "its own time (its start, wall time, machine and the trials it ran):"]  # fmt: skip
    lines += [f"  {k}. {_invocation(i)}" for k, i in enumerate(invs, 1)]
    for name, learner in (info.get("learners") or {}).items():
        lines.append(
            f"- Plug-in `{name}`: `{learner.get('class')}`, budget family "
            f"`{learner.get('family')}`."
        )
    return lines + _versions(invs, versions())


def _took(seconds: Any) -> str:
    if seconds is None:
        return "did not end (its driver was stopped or lost)"
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


def _invocation(inv: dict[str, Any]) -> str:
    """One invocation as a line: command, where it came from, start, wall time, trials run."""
    start = str(inv.get("start") or "")
    when = f"started {start.replace('T', ' ').replace('+00:00', ' UTC')}, " if start else ""
    ran = inv.get("trials_run")
    ran_s = "" if ran is None else f", {ran} trial{'s' * (ran != 1)} run"
    failed = f" ({inv['failed']} failed)" if inv.get("failed") else ""
    stopped = f", stopped by {inv['stopped_by']}" if inv.get("stopped_by") else ""
    source = f" (carried over from `{inv['source']}`)" if inv.get("source") else ""
    on = f" on {inv['machine']}" if inv.get("machine") else ""
    command = inv.get("command") or "smembed suite run"
    return f"`{command}`{source}: {when}{_took(inv.get('wall_time'))}{on}{ran_s}{failed}{stopped}."


def _versions(invs: list[dict[str, Any]], here: dict[str, str]) -> list[str]:
    """Return the Versions lines: one per set the invocations recorded (else this report's)."""
    groups: dict[str, list[int]] = {}
    for k, inv in enumerate(invs, 1):
        if isinstance(inv.get("versions"), dict):
            text = ", ".join(f"{p} {v}" for p, v in inv["versions"].items())
            groups.setdefault(text, []).append(k)
    if not groups:
        return [f"- Versions: {', '.join(f'{k} {v}' for k, v in here.items())} (of this report)."]
    none = [k for k, inv in enumerate(invs, 1) if not isinstance(inv.get("versions"), dict)]
    unknown = f"; invocation {', '.join(map(str, none))} recorded none" if none else ""
    if len(groups) == 1 and not none:
        return [f"- Versions: {next(iter(groups))}."]
    return [
        f"- Versions (invocation {', '.join(map(str, ks))}{unknown}): {text}."
        for text, ks in groups.items()
    ]


def readme_run(folder: Any) -> tuple[str, str]:
    """Return the README Leaderboard's partial-run note and its run line, for both formats.

    The run line names the suite, the seeds, the wall time and machine, and the command; a
    run of a suite that was the default then and is not now gets its ``--suite`` name, so that
    the command still runs what it ran.
    """
    from smembed.benchmarks.suite.folder import read_info
    from smembed.benchmarks.suite.results import read_trials

    info, trials = read_info(folder), read_trials(folder).values()
    seeds = sorted({int(t["seed"]) for t in trials})
    seeds_s = f", seeds {seeds[0]}..{seeds[-1]}" if seeds else ""
    wall = info.get("wall_time")
    took = f", {wall / 60:.0f} min on {info.get('machine', '?')}" if wall else ""
    finished = sum(1 for t in trials if t["status"] != "failed")
    planned = int(info.get("planned") or 0)
    partial = (
        f" **Partial run: {finished} of {planned} planned trials.**" if planned > finished else ""
    )
    command = info.get("command") or "smembed suite run"
    tag = str(info.get("suite", "?"))
    if (
        "--suite" not in command
        and command.startswith("smembed suite run")
        and tag != _default_tag()
    ):
        # run on the then default suite: name it, or the command would now run the newest
        command = command.replace("smembed suite run", f"smembed suite run --suite {tag}", 1)
    return partial, f"Suite `{tag}`{seeds_s}{took}: `{command}`"


def _default_tag() -> str:
    """Return the tag (``geometry-v4``) of the suite ``smembed suite run`` runs by default."""
    from smembed.benchmarks.suite.definition import DEFAULT_SUITE

    return DEFAULT_SUITE.stem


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
