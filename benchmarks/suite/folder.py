"""A suite run's output folder, apart from its tables: what it holds, where it came from.

Beside ``results.csv`` and ``trials.csv`` (:mod:`~smembed.benchmarks.suite.results`) the folder
holds ``suite.yml`` (the suite it was made with), ``run.json`` (its version, the command:
:func:`read_info`, :func:`command_line`), ``definitions.json`` (the definition behind each
trial's fingerprint: :mod:`~smembed.benchmarks.suite.fingerprint`) and, while a driver or a
report writes it, ``.lock`` (:func:`lock`). :func:`prepare_folder` checks a folder against the
run before anything is written (its suite version, ``--resume``, and that every finished trial
ran with the definition the run gives), :func:`_keep_damaged` keeps a copy of damaged tables
before a resume repairs them, and :func:`mirror_to_storage` copies the folder to ``--storage``.

Folders made before fingerprints (``results/suite``, ``suite-v1``, ``suite-v2``) have none in
``trials.csv``: on ``--resume`` their ``suite.yml`` is taken as the definition their trials ran
with, checked against the run's like a recorded one, and recorded for them (a note on stderr
says so); the report reads them as before.

``run.json`` keeps every invocation that wrote the folder (:func:`invocations`: its command as
given, start, wall time, trials planned and run, host, machine, package versions), appended by
:func:`begin_invocation` and completed by :func:`end_invocation`, never overwritten; a folder
made by ``smembed suite add`` starts with those of the folder it copied, marked with
``source``. A ``run.json`` from before (one ``command`` and ``wall_time``) reads as one
invocation. :func:`not_run` says which (experiment, seed) cells a learner has no trial on.
"""

from __future__ import annotations

import json
import shlex
import shutil
import socket
import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import FolderLock, naming
from smembed.benchmarks.suite import fingerprint, integrity
from smembed.benchmarks.suite.definition import REFERENCES, Suite, SuiteError, load_suite
from smembed.benchmarks.suite.plan import RunConfig, _storage
from smembed.benchmarks.suite.results import (
    DONE,
    RESULTS,
    RUN_INFO,
    SUITE_COPY,
    TRIALS,
    read_trials,
)
from smembed.benchmarks.suite.trial import TrialSpec, trial_id


def prepare_folder(config: RunConfig) -> dict[str, dict[str, Any]]:
    """Check the output folder against the run; return the trials it has finished.

    Raises
    ------
    SuiteError
        A folder made with another suite version (``-o``), or one that holds results while
        ``--resume`` is not given.
    """
    out = config.output
    info_path = out / RUN_INFO
    if info_path.exists():
        tag = read_info(out).get("suite")
        if tag != config.suite.tag:
            raise SuiteError(
                f"-o {out} holds results of suite {tag!r}, not {config.suite.tag!r}: choose "
                "another output folder (or the --suite it was made with)."
            )
        if not config.resume:
            raise SuiteError(
                f"-o {out} already holds a run of {tag}: pass --resume to finish it, or choose "
                "another output folder (nothing was changed)."
            )
    elif (out / RESULTS).exists():
        raise SuiteError(f"-o {out} holds a results.csv without run.json; choose another folder.")
    return read_trials(out) if config.resume else {}


def scale_of(suite: Suite, quick: bool) -> float:
    """Return a run's budget scale: the suite's ``quick.budget_scale`` with ``--quick``, else 1."""
    return float(suite.quick_budget_scale) if quick else 1.0


def check_definitions(
    config: RunConfig,
    finished: dict[str, dict[str, Any]],
    flag: str = "-o",
    then: str = "a run folder holds one definition, so the changed suite runs into another "
    "output folder (nothing was changed)",
) -> tuple[dict[str, dict[str, Any]], int]:
    """Refuse a resume whose suite defines a finished trial otherwise than it ran.

    A trial without a fingerprint (a folder from before them) is taken to have run with the
    folder's ``suite.yml``; it is checked as a recorded one and gets that fingerprint
    (``finished`` is updated, and written with the tables). The folder is only read. A
    refusal is one line: ``flag`` and the folder, the trial and field, then ``then``.

    Returns
    -------
    definitions : dict
        ``definitions.json``'s mapping, with those of the trials from before fingerprints.
    legacy : int
        How many finished trials had no fingerprint.
    """
    out, suite = config.output, config.suite
    done = {k: v for k, v in finished.items() if v.get("status") in DONE}
    recorded = fingerprint.read_definitions(out)
    legacy = [k for k, v in done.items() if not v.get(fingerprint.COLUMN)]
    if legacy and (out / SUITE_COPY).exists():
        before = load_suite(out / SUITE_COPY)
        scale = scale_of(before, bool(read_info(out).get("quick")))
        for tid in legacy:
            row = done[tid]
            if row["experiment"] not in before.experiments:
                continue  # the comparison below names it
            spec = fingerprint.spec_of(
                before, row["experiment"], row["algo"], int(row["seed"]), scale
            )
            fields = fingerprint.definition(before, spec, entries=False)  # not known
            row[fingerprint.COLUMN] = fingerprint.fingerprint(fields)
            recorded.setdefault(row[fingerprint.COLUMN], fields)
    problem = fingerprint.compare(
        suite, {k: v for k, v in done.items() if v.get(fingerprint.COLUMN)}, recorded,
        scale_of(suite, config.quick), "ran with", f"--suite {suite.path} gives",
    )  # fmt: skip
    if problem:
        raise SuiteError(f"{flag} {out}: {problem}: {then}.")
    return recorded, len(legacy)


def lock(config: RunConfig) -> FolderLock:
    """Return the lock of ``-o`` for this run (the folder is made; :class:`FolderLock`)."""
    config.output.mkdir(parents=True, exist_ok=True)
    return FolderLock(
        config.output, config.command or command_line(config), f"-o {config.output}", SuiteError
    )


def read_info(folder: Path) -> dict[str, Any]:
    """``run.json`` of a folder ({} when there is none); unreadable: :class:`SuiteError`."""
    path = folder / RUN_INFO
    if not path.exists():
        return {}
    try:
        info = json.loads(path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SuiteError(f"{path} is not the JSON a suite run writes ({e}).") from e
    if not isinstance(info, dict):
        raise SuiteError(f"{path} is not the JSON a suite run writes (not a mapping).")
    return info


def _keep_damaged(out: Path, verdict: integrity.Verdict) -> None:
    """Copy the damaged tables aside and say on stderr which trials run again."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    for name in (RESULTS, TRIALS):
        if (out / name).exists():
            kept = out / f"{name}.damaged-{stamp}"
            try:
                shutil.copy2(out / name, kept)
            except OSError as e:  # a full disk: no half copy is left
                kept.unlink(missing_ok=True)
                raise naming(e, kept) from e
    for line in verdict.problems:
        print(f"resume: {line}", file=sys.stderr)
    print(
        "resume: the trials named run again (their rows are not intact); the tables as found "
        f"are kept as {out / RESULTS}.damaged-{stamp} and {TRIALS}.damaged-{stamp}",
        file=sys.stderr,
        flush=True,
    )


#: The ``--storage`` targets whose failed copy was already said (once per process).
_MIRROR_WARNED: set[str] = set()


def mirror_to_storage(config: RunConfig, out: Path) -> None:
    """Copy the output folder ``out`` to ``config.storage`` (nothing without one).

    A copy that fails (the storage went away, its disk is full) is one line on stderr, once
    per run: the run goes on in ``-o``, and the next trial's copy tries again.
    """
    if not config.storage:
        return
    import pyarrow.fs as pafs

    try:
        fs, path = _storage(config.storage)
        fs.create_dir(path, recursive=True)
        pafs.copy_files(str(out.resolve()), path, destination_filesystem=fs)
    except (OSError, SuiteError) as e:
        if config.storage not in _MIRROR_WARNED:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            print(
                f"--storage {config.storage}: could not copy {out} there ({first}); the run "
                "goes on in -o, and each trial tries again",
                file=sys.stderr,
                flush=True,
            )
            _MIRROR_WARNED.add(config.storage)


def command_line(config: RunConfig) -> str:
    """Return the command that makes this run (for ``run.json`` and the summary)."""
    from smembed.benchmarks.suite.definition import DEFAULT_SUITE

    parts = ["smembed", "suite", "run"]
    if Path(config.suite.path).resolve() != DEFAULT_SUITE.resolve():
        parts += ["--suite", config.suite.path]
    for flag, value in (("--algos", config.algorithms), ("--experiments", config.experiments)):
        if value:
            parts += [flag, *value]
    if config.seeds is not None:
        parts += ["--seeds", str(config.seeds)]
    if config.quick:
        parts.append("--quick")
    if config.max_concurrent:
        parts += ["--max-concurrent", str(config.max_concurrent)]
    if config.retries != 1:
        parts += ["--retries", str(config.retries)]
    for flag, text in (("--address", config.address), ("--storage", config.storage)):
        if text:
            parts += [flag, text]
    parts += ["-o", str(config.output)]
    return shlex.join(parts)


def resume_command(config: RunConfig) -> str:
    """Return the command that finishes this run (``suite add``'s own, for a folder it made)."""
    return (config.command or command_line(config)) + " --resume"


# -- run.json: one record per invocation -----------------------------------------------------
#: The key of an invocation carried over from the folder a ``suite add`` copied: that folder.
SOURCE = "source"


def invocations(info: dict[str, Any]) -> list[dict[str, Any]]:
    """Return the invocations ``run.json`` records, oldest first.

    A folder from before they were recorded has one ``command``, ``wall_time`` and
    ``planned``: it is read as one invocation of unknown start and trials run.
    """
    if isinstance(info.get("invocations"), list):
        return [dict(i) for i in info["invocations"] if isinstance(i, dict)]
    if not info.get("command") and not info.get("wall_time"):
        return []
    keys = ("command", "wall_time", "planned", "machine")
    return [{"start": None, "trials_run": None, **{k: info.get(k) for k in keys}}]


def own(invs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Return the invocations that wrote this folder (not those carried over from a source)."""
    return [i for i in invs if not i.get(SOURCE)]


def begin_invocation(config: RunConfig, specs: list[TrialSpec], held: list[str]) -> dict[str, Any]:
    """Return ``run.json`` as a run starts: the folder's record with this invocation appended.

    ``held``: the ids of the trials ``trials.csv`` holds. ``command`` stays the one that made
    the folder, ``wall_time`` sums this folder's own invocations, and ``planned`` counts every
    trial any invocation planned (:func:`planned_total`).
    """
    from smembed.benchmarks.common.machine import machine, versions

    before = read_info(config.output)
    invoked = config.invocation or (config.command or command_line(config)) + (
        " --resume" if config.resume else ""
    )
    learners = [s.algo for s in specs if s.algo not in REFERENCES]
    now = {
        "command": invoked,
        "start": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "wall_time": None,
        "trials_run": 0,
        "planned": len(specs),
        "selection": {
            "experiments": list(dict.fromkeys(s.experiment.id for s in specs)),
            "algorithms": list(dict.fromkeys(learners)),
            "seeds": 1 + max((s.seed for s in specs), default=-1),
        },
        "host": socket.gethostname(),
        "machine": machine(model=True),
        "versions": versions(),
    }
    invs = [*invocations(before), now]
    info = {
        "suite": config.suite.tag,
        "command": before.get("command") or config.command or command_line(config),
        "quick": config.quick,
        "machine": before.get("machine") or machine(model=False),
        "wall_time": 0.0,
        "planned": planned_total(invs, config.suite.references, held),
    }
    if config.suite.learners:
        info["learners"] = learner_record(config.suite, scale_of(config.suite, config.quick))
    return _totals({**info, "invocations": invs})


def end_invocation(info: dict[str, Any], result: dict[str, Any]) -> dict[str, Any]:
    """Return ``run.json`` with the last invocation's wall time, trials run and failures."""
    last = info["invocations"][-1]
    last.update(wall_time=result["wall_time"], trials_run=len(result["ran"]))
    last["failed"] = sum(1 for t in result["ran"] if t in set(result["failed"]))
    if result.get("signal") is not None:
        import signal

        last["stopped_by"] = signal.Signals(result["signal"]).name
    return _totals(info)


def _totals(info: dict[str, Any]) -> dict[str, Any]:
    info["wall_time"] = float(sum(i.get("wall_time") or 0.0 for i in own(info["invocations"])))
    return info


def planned_total(invs: list[dict[str, Any]], references: Any, held: list[str]) -> int:
    """Return how many trials the folder's invocations planned together (each counted once).

    An invocation's plan is its ``selection`` (experiments x references and learners x
    seeds); one from before invocations were recorded planned what the folder holds, and at
    least its ``planned``.
    """
    ids: set[str] = set()
    least = 0
    for inv in invs:
        sel = inv.get("selection")
        if isinstance(sel, dict):
            ids |= {trial_id(e, a, s) for s in range(int(sel.get("seeds") or 0))
                    for e in sel.get("experiments") or []
                    for a in (*references, *(sel.get("algorithms") or []))}  # fmt: skip
        else:
            ids |= set(held)
            least = max(least, int(inv.get("planned") or 0))
    return max(len(ids), least)


def learner_record(suite: Suite, scale: float) -> dict[str, dict[str, Any]]:
    """Each plug-in of ``suite.learners``: its class, family and budget per experiment."""
    return {
        name: {
            "class": cls,
            "family": suite.family(name),
            "budget": {e: suite.budget(e, name, scale) for e in suite.experiments},
        }
        for name, cls in suite.learners.items()
    }


# -- what a learner did not run ----------------------------------------------------------------
def not_run(folder: Path) -> dict[str, dict[str, list[int]]]:
    """Return, per learner, the cells the folder's other learners have trials on and it has not.

    A cell is an (experiment, seed); a trial is any row of ``trials.csv`` (done, skipped with
    its reason, or failed). A learner added to a run on fewer experiments or seeds (``suite
    add --experiments/--seeds``, ``suite run --resume --algos``) is compared with the others
    only where both ran; this says where it was not.

    Returns
    -------
    dict
        learner -> experiment -> the seeds it has no trial on (learners missing none left out).
    """
    trials = [t for t in read_trials(folder).values() if t.get("algo") not in REFERENCES]
    cells = list(dict.fromkeys((t["experiment"], int(t["seed"])) for t in trials))
    have: dict[str, set[tuple[str, int]]] = {}
    for t in trials:
        have.setdefault(t["algo"], set()).add((t["experiment"], int(t["seed"])))
    out: dict[str, dict[str, list[int]]] = {}
    for algo, ran in have.items():
        for e, seed in cells:
            if (e, seed) not in ran:
                out.setdefault(algo, {}).setdefault(e, []).append(seed)
    return {a: {e: sorted(s) for e, s in exps.items()} for a, exps in out.items()}


def not_run_lines(folder: Path) -> list[str]:
    """Return the summary's line naming what each learner did not run ([] when none)."""
    missing = not_run(folder)
    if not missing:
        return []
    seeds_of: dict[str, set[int]] = {}
    for t in read_trials(folder).values():
        seeds_of.setdefault(t["experiment"], set()).add(int(t["seed"]))
    parts = []
    for algo, exps in missing.items():
        where = [
            f"{e} (every seed)"
            if set(s) >= seeds_of.get(e, set())
            else f"{e} (seed{'s' * (len(s) > 1)} {', '.join(map(str, s))})"
            for e, s in exps.items()
        ]
        parts.append(f"{algo} on {', '.join(where)}")
    return [
        "- **Not run** (no trial where the other learners have one, so no comparison there): "
        + "; ".join(parts)
        + "."
    ]
