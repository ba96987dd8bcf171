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
"""

from __future__ import annotations

import json
import shlex
import shutil
import sys
import time
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import FolderLock, naming
from smembed.benchmarks.suite import fingerprint, integrity
from smembed.benchmarks.suite.definition import Suite, SuiteError, load_suite
from smembed.benchmarks.suite.plan import RunConfig, _storage
from smembed.benchmarks.suite.results import (
    DONE,
    RESULTS,
    RUN_INFO,
    SUITE_COPY,
    TRIALS,
    read_trials,
)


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
    config: RunConfig, finished: dict[str, dict[str, Any]]
) -> tuple[dict[str, dict[str, Any]], int]:
    """Refuse a resume whose suite defines a finished trial otherwise than it ran.

    A trial without a fingerprint (a folder from before them) is taken to have run with the
    folder's ``suite.yml``; it is checked as a recorded one and gets that fingerprint
    (``finished`` is updated, and written with the tables).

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
            fields = fingerprint.definition(before, spec)
            row[fingerprint.COLUMN] = fingerprint.fingerprint(fields)
            recorded.setdefault(row[fingerprint.COLUMN], fields)
    problem = fingerprint.compare(
        suite, {k: v for k, v in done.items() if v.get(fingerprint.COLUMN)}, recorded,
        scale_of(suite, config.quick), "ran with", f"--suite {suite.path} gives",
    )  # fmt: skip
    if problem:
        raise SuiteError(
            f"-o {out}: {problem}: a run folder holds one definition, so the changed suite "
            "runs into another output folder (nothing was changed)."
        )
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
    """Return the command that finishes this run."""
    return command_line(config) + " --resume"
