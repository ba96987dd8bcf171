"""Are a suite folder's tables intact? ``results.csv`` checked against ``trials.csv``.

Every finished trial records in ``trials.csv`` how many rows it wrote (``n_rows``) and a
checksum of them (``checksum``: SHA-256 over the rows' text, see :func:`checksum`). Reading a
folder back, a finished trial is *intact* when its rows in ``results.csv`` decode, number
``n_rows``, repeat no row key (checkpoint, and draw for the band's rows) and give the same
checksum. ``smembed suite report`` refuses a
folder with a damaged trial (exit 2, one line naming the trial and the file); ``smembed suite
run --resume`` re-runs exactly the damaged trials, after keeping a copy of the damaged file.

Both tables are read byte by byte here rather than with ``open(path)`` so that a cut or
garbled file is found, not raised: bytes that are not UTF-8, a record with the wrong number of
fields, and a last record with no end of line (a write cut short) each make a *bad row*, which
is left out and named with its line. Rows of trials that ``trials.csv`` does not list are those
of trials still running or cut off by a crash: they are not damage (resume drops them and runs
the trial again; the report does not score them).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

#: The status of a trial whose rows are final (and so checked).
FINISHED = ("done", "skipped")


def _canonical(row: Mapping[str, str]) -> str:
    """One row as text independent of column order and of columns it leaves empty."""
    return json.dumps({k: v for k, v in row.items() if v not in ("", None)}, sort_keys=True)


def checksum(rows: Iterable[Mapping[str, str]]) -> str:
    """Return the checksum of a trial's rows as ``results.csv`` holds them (text values).

    The first 16 hex digits of SHA-256 over the sorted canonical rows: independent of row
    order and of columns added to the file later (they are empty in older rows).
    """
    h = hashlib.sha256()
    for line in sorted(_canonical(r) for r in rows):
        h.update(line.encode("utf-8", "surrogateescape") + b"\n")
    return h.hexdigest()[:16]


@dataclass(frozen=True)
class BadRow:
    """A record of a table that could not be read as a row."""

    file: str
    line: int
    what: str
    trial: str | None = None

    def text(self) -> str:
        """One line naming the file, the line and (when readable) the trial."""
        of = f" (trial {self.trial})" if self.trial else ""
        return f"{self.file} line {self.line}{of}: {self.what}"


@dataclass
class Table:
    """A CSV table as read back: its columns, its good rows, and the records that were bad."""

    path: Path
    columns: list[str] = field(default_factory=list)
    rows: list[dict[str, str]] = field(default_factory=list)
    bad: list[BadRow] = field(default_factory=list)
    unreadable: str | None = None
    """Why the whole file cannot be used (no header, a header that is not UTF-8)."""


def _readable(cell: str) -> bool:
    # surrogateescape turns every byte that is not UTF-8 into a lone surrogate
    return not any("\udc80" <= ch <= "\udcff" or ch == "\x00" for ch in cell)


def read_table(path: Path, key: str = "trial") -> Table:
    """Read a CSV table the suite wrote, keeping what is good and naming what is not.

    Parameters
    ----------
    path : Path
        ``results.csv`` or ``trials.csv`` (a missing file is an empty table).
    key : str
        The column that names a record's trial (shown with a bad record when readable).
    """
    table = Table(path)
    if not path.exists():
        return table
    data = path.read_bytes()
    if not data:
        return table
    text = data.decode("utf-8", errors="surrogateescape")
    complete = text.endswith("\n")
    reader = csv.reader(io.StringIO(text, newline=""))
    name = path.name
    try:
        header = next(reader)
    except (StopIteration, csv.Error) as e:
        table.unreadable = f"{name} has no readable header ({e})"
        return table
    if not all(_readable(c) for c in header) or key not in header:
        table.unreadable = f"{name}'s header is not UTF-8 text with a {key!r} column"
        return table
    table.columns = header
    k = header.index(key)
    records: list[tuple[int, list[str]]] = []
    try:
        for record in reader:
            records.append((reader.line_num, record))
    except csv.Error as e:
        table.bad.append(BadRow(name, reader.line_num, f"not a CSV record ({e}); the rest unread"))
    for i, (line, record) in enumerate(records):
        trial = record[k] if len(record) > k and _readable(record[k]) else None
        if not all(_readable(c) for c in record):
            table.bad.append(BadRow(name, line, "not UTF-8 text", trial))
        elif i == len(records) - 1 and not complete:
            table.bad.append(BadRow(name, line, "cut short (the last line has no end)", trial))
        elif len(record) != len(header):
            what = f"has {len(record)} fields, the header {len(header)}"
            table.bad.append(BadRow(name, line, what, trial))
        elif record:
            table.rows.append(dict(zip(header, record, strict=True)))
    return table


@dataclass
class Verdict:
    """What :func:`verify` found."""

    damaged: dict[str, list[str]] = field(default_factory=dict)
    """Trial id -> why its rows are not intact (each a line naming the file)."""
    problems: list[str] = field(default_factory=list)
    """Every problem, one line each (damaged trials and bad records of no known trial)."""

    @property
    def ok(self) -> bool:
        """True when every finished trial is intact and every record could be read."""
        return not self.problems


def verify(results: Table, trials: Table) -> Verdict:
    """Check every finished trial of ``trials`` against its rows in ``results``."""
    verdict = Verdict()

    def damage(trial: str | None, line: str) -> None:
        verdict.problems.append(line)
        if trial is not None:
            verdict.damaged.setdefault(trial, []).append(line)

    for whole in (trials.unreadable, results.unreadable):
        if whole:
            damage(None, whole)
    for bad in trials.bad:
        damage(None, bad.text())  # its trial is unknown, so not finished: resume reruns it
    finished = {r["trial"]: r for r in trials.rows if r.get("status") in FINISHED}
    for bad in results.bad:
        damage(bad.trial if bad.trial in finished else None, bad.text())
    from smembed.benchmarks.suite.trial import row_key

    by_trial: dict[str, list[dict[str, str]]] = defaultdict(list)
    for r in results.rows:
        by_trial[r["trial"]].append(r)
    name = results.path.name
    for tid, t in finished.items():
        rows = by_trial.get(tid, [])
        try:
            expected = int(t.get("n_rows") or "")
        except ValueError:
            count = t.get("n_rows")
            damage(tid, f"{trials.path.name}: trial {tid} records no row count ({count!r})")
            continue
        # (checkpoint, draw): the band's draws share a checkpoint, a bridge its lower end's
        # (trial.row_key)
        keys = Counter(row_key(r)[1:] for r in rows)
        twice = [k[0] + (f" (draw {k[1]})" if k[1] else "") for k, n in keys.items() if n > 1]
        if len(rows) != expected:
            damage(tid, f"{name}: trial {tid} has {len(rows)} rows; trials.csv records {expected}")
        elif twice:
            damage(tid, f"{name}: trial {tid} has checkpoint {twice[0]} more than once")
        elif t.get("checksum") and checksum(rows) != t["checksum"]:
            damage(tid, f"{name}: trial {tid}'s rows differ from the checksum trials.csv records")
    return verdict
