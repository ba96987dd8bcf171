"""A suite run's output folder, apart from its tables: what it holds, where it came from.

Beside ``results.csv`` and ``trials.csv`` (:mod:`~smembed.benchmarks.suite.results`) the folder
holds ``suite.yml`` (the suite it was made with) and ``run.json`` (its version, the command:
:func:`read_info`, :func:`command_line`). :func:`prepare_folder` checks a folder against the run
before anything is written, :func:`_keep_damaged` keeps a copy of damaged tables before a resume
repairs them, and :func:`mirror_to_storage` copies the folder to ``--storage``.
"""

from __future__ import annotations

import json
import shlex
import shutil
import sys
import time
from pathlib import Path
from typing import Any

from smembed.benchmarks.suite import integrity
from smembed.benchmarks.suite.definition import SuiteError
from smembed.benchmarks.suite.plan import RunConfig, _storage
from smembed.benchmarks.suite.results import RESULTS, RUN_INFO, TRIALS, read_trials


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
            shutil.copy2(out / name, out / f"{name}.damaged-{stamp}")
    for line in verdict.problems:
        print(f"resume: {line}", file=sys.stderr)
    print(
        "resume: the trials named run again (their rows are not intact); the tables as found "
        f"are kept as {out / RESULTS}.damaged-{stamp} and {TRIALS}.damaged-{stamp}",
        file=sys.stderr,
        flush=True,
    )


def mirror_to_storage(config: RunConfig, out: Path) -> None:
    """Copy the output folder ``out`` to ``config.storage`` (nothing without one)."""
    if not config.storage:
        return
    import pyarrow.fs as pafs

    fs, path = _storage(config.storage)
    fs.create_dir(path, recursive=True)
    pafs.copy_files(str(out.resolve()), path, destination_filesystem=fs)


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
