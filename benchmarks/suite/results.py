"""A suite run's two tables: ``results.csv`` (rows) and ``trials.csv`` (finished trials).

- ``results.csv``: one row per checkpoint of every trial (``trial``, ``attempt``,
  ``experiment``, ``algo``, ``seed``, ``budget`` and every column of the embedding
  callback's row; the optimal-policy band's rows are its draws, numbered by ``draw``: a row's
  key is :func:`trial.row_key`). :class:`ResultsTable` appends and flushes it row by row, so a
  crash loses at most the checkpoint in flight; a new column widens the file.
- ``trials.csv``: one row per finished trial (:data:`TRIAL_COLUMNS`): ``done``, ``skipped``
  (with the reason) or ``failed`` (with the error, after Ray's retries), with how many rows it
  wrote, their checksum (:mod:`benchmarks.suite.integrity`), the Ray node it ran on and the
  fingerprint of the suite definition it ran with (:mod:`benchmarks.suite.fingerprint`);
  for a learner, the class it was built from (``class``: a registry name's class, or a
  plug-in's ``package.module:ClassName``) and its budget ``family``.
  :func:`write_trials` rewrites it atomically (a temporary file, fsync, ``os.replace``) after
  every trial.

:func:`check_tables` verifies the one against the other.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import naming, write_csv_atomic
from smembed.benchmarks.suite import integrity

RESULTS, TRIALS, SUITE_COPY, RUN_INFO = "results.csv", "trials.csv", "suite.yml", "run.json"
TRIAL_COLUMNS = (
    "trial",
    "experiment",
    "algo",
    "seed",
    "status",
    "reason",
    "error",
    "attempt",
    "n_rows",
    "checksum",
    "node",
    "wall_time",
    "eval_time",
    "task_time",
    "driver_time",
    "definition",
    "class",
    "family",
)
DONE = ("done", "skipped")


class ResultsTable:
    """``results.csv``: rows appended and flushed one by one; columns widen when rows bring more.

    Parameters
    ----------
    path : Path
        The CSV file (created on the first row).
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        read = integrity.read_table(path)
        self.read = read
        """The table as found (its bad records and whether it was readable at all)."""
        self.columns: list[str] = list(read.columns)
        self.rows: list[dict[str, str]] = read.rows

    def of(self, trial: str) -> list[dict[str, str]]:
        """Return the rows of one trial."""
        return [r for r in self.rows if r.get("trial") == trial]

    def add(self, row: dict[str, Any]) -> None:
        """Append one row (values formatted as text; None is empty)."""
        text = {k: _cell(v) for k, v in row.items()}
        new = [k for k in text if k not in self.columns]
        self.rows.append(text)
        if new or not self.path.exists():
            self.columns += new
            self._rewrite()
            return
        line = io.StringIO(newline="")
        csv.DictWriter(line, fieldnames=self.columns).writerow(text)
        data = memoryview(line.getvalue().encode("utf-8"))
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        try:
            end = os.lseek(fd, 0, os.SEEK_END)
            try:
                while data:
                    data = data[os.write(fd, data) :]
                os.fsync(fd)
            except OSError as e:  # a full disk: no half row is left at the end of the file
                self.rows.pop()
                with contextlib.suppress(OSError):
                    os.ftruncate(fd, end)
                raise naming(e, self.path) from e
        finally:
            os.close(fd)

    def drop(self, trials: Iterable[str], rewrite: bool = False) -> int:
        """Remove every row of the given trials; return how many rows went.

        The file is rewritten when rows went, or when ``rewrite`` (to leave out bad records).
        """
        gone = set(trials)
        keep = [r for r in self.rows if r.get("trial") not in gone]
        n = len(self.rows) - len(keep)
        self.rows = keep
        if n or (rewrite and self.path.exists()):
            self._rewrite()
        return n

    def _rewrite(self) -> None:
        write_csv_atomic(self.path, self.columns, self.rows)


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def read_trials(folder: Path) -> dict[str, dict[str, str]]:
    """``trials.csv`` as trial id -> row (empty when there is none; bad records left out)."""
    return {r["trial"]: r for r in integrity.read_table(folder / TRIALS).rows}


def write_trials(folder: Path, trials: dict[str, dict[str, Any]]) -> None:
    """Rewrite ``trials.csv`` atomically."""
    rows = ({k: _cell(row.get(k)) for k in TRIAL_COLUMNS} for row in trials.values())
    write_csv_atomic(folder / TRIALS, TRIAL_COLUMNS, rows)


def check_tables(folder: Path) -> tuple[integrity.Verdict, integrity.Table, integrity.Table]:
    """Verify ``results.csv`` against ``trials.csv`` (see :mod:`benchmarks.suite.integrity`)."""
    results = integrity.read_table(folder / RESULTS)
    trials = integrity.read_table(folder / TRIALS)
    return integrity.verify(results, trials), results, trials
