"""Writes that a signal, a crash or a full disk cannot cut in half, shared by every command.

:func:`save_atomic`, :func:`write_status`, :func:`write_csv_atomic` and :func:`write_text_atomic`
write a temporary file in the target's folder and ``os.replace`` it over the target (fsynced
first): a reader, or a crash, sees the old file or the complete new one. When the write fails
(a full disk, a read-only folder) the temporary file is removed and the ``OSError`` names the
target (:func:`naming`); :func:`output_error` turns one into the one line the CLI prints.
:func:`replacing_outputs` makes a *set* of files one write: the old set stays until the new one
is whole. :class:`FolderLock` keeps a second writer out of a folder. :data:`STATUS_FILE` is the
name of a run's status record (``docs/reliability.md``).

Stopping on SIGINT/SIGTERM (:class:`StopOnSignal`) is :mod:`~smembed.benchmarks.common.signals`'s,
importable from here too.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import json
import os
import shutil
import socket
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.errors import OutputError
from smembed.benchmarks.common.signals import Interrupted, StopOnSignal, hold_signals

__all__ = [
    "STATUS_FILE",
    "FolderLock",
    "Interrupted",
    "StopOnSignal",
    "hold_signals",
    "is_output_error",
    "naming",
    "output_error",
    "replacing_outputs",
    "save_atomic",
    "writable_problem",
    "write_csv_atomic",
    "write_status",
    "write_text_atomic",
]

STATUS_FILE = "status.yml"
#: errno values of a write that the machine refused (not a bug of ours): a full disk or quota,
#: a read-only file system, a file too large. (A folder without write permission is found
#: before a run starts, by :func:`writable_problem`.)
OUTPUT_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EFBIG)


def is_output_error(error: BaseException) -> bool:
    """Whether ``error`` is a write the machine refused (a full disk, a read-only folder)."""
    return isinstance(error, OSError) and error.errno in OUTPUT_ERRNOS


def naming(error: OSError, path: str | Path, instead_of: str | Path | None = None) -> OSError:
    """Return ``error`` naming ``path`` (``f.write`` errors name no file).

    An error that names a file already keeps it, unless that is ``instead_of`` (a temporary
    name the user never sees).
    """
    if error.filename and (instead_of is None or str(error.filename) != str(instead_of)):
        return error
    named = type(error)(error.errno, error.strerror or str(error), str(path))
    named.__cause__ = error
    return named


def output_error(error: OSError, then: str = "") -> OutputError:
    """One line for a refused write: the file, the reason, and ``then`` (what was kept...)."""
    what = error.strerror or str(error)
    code = errno.errorcode.get(error.errno or 0, "")
    where = f"cannot write {error.filename}" if error.filename else "cannot write"
    text = f"{where}: {what}" + (f" ({code})" if code else "")
    return OutputError(text + (f"; {then}" if then else ""))


@contextlib.contextmanager
def _temporary(path: Path, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary name beside ``path``; remove it unless it was moved over ``path``.

    An ``OSError`` inside names ``path``.
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}{suffix}")
    try:
        yield tmp
    except OSError as e:
        named = naming(e, path, instead_of=tmp)
        if named is e:
            raise
        raise named from e
    finally:
        with contextlib.suppress(OSError):
            os.remove(tmp)


def _fsync(path: Path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def save_atomic(model: Any, path: Path) -> None:
    """``model.save`` to a temporary file in ``path``'s folder, then ``os.replace`` it.

    A reader sees the old file or the complete new one, never a half-written zip; a save
    that fails leaves no temporary file, and its ``OSError`` names ``path``.
    """
    # The suffix is .zip, so savers that append one to other names (SB3's) write to ``tmp``.
    with _temporary(path, suffix=".zip") as tmp:
        model.save(tmp)
        _fsync(tmp)
        os.replace(tmp, path)


def write_status(run_dir: Path, status: str, **fields: Any) -> None:
    """Write ``<run_dir>/status.yml`` atomically: ``status``, the time, and ``fields``."""
    import yaml

    record = {"status": status, "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **fields}
    path = run_dir / STATUS_FILE
    text = yaml.safe_dump(_yaml_safe(record), sort_keys=False)
    try:
        write_text_atomic(path, text)
    except OSError as e:
        if e.errno not in (errno.ENOSPC, errno.EDQUOT) or not path.is_file():
            raise
        # A full disk has no room for a second copy: the record is rewritten in place, in the
        # room it holds already (a stale ``running`` would say the run is still going).
        data = text.encode("utf-8")
        with open(path, "r+b", buffering=0) as f:
            if f.write(data) != len(data):
                raise naming(OSError(errno.ENOSPC, "No space left on device"), path) from e
            f.truncate(len(data))
            os.fsync(f.fileno())


def _yaml_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _yaml_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_yaml_safe(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, type):
        return f"{value.__module__}.{value.__qualname__}"
    return repr(value)


def write_csv_atomic(path: Path, columns: Iterable[str], rows: Iterable[dict[str, Any]]) -> None:
    """Write a CSV table to a temporary file, fsync it and ``os.replace`` it over ``path``.

    A reader (or a crash) sees the old file or the complete new one, never half of one.
    """
    with _temporary(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=list(columns), extrasaction="ignore")
            writer.writeheader()
            writer.writerows(rows)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)


def write_text_atomic(path: Path, text: str) -> None:
    """``path.write_text(text)`` through a temporary file and ``os.replace``."""
    with _temporary(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)


def writable_problem(folder: str | Path) -> str | None:
    """Why ``folder`` cannot be made and written (None when it can); writes nothing that stays.

    A temporary file in the nearest existing folder tells (``os.access`` says yes to root on
    a read-only mount).
    """
    path = Path(folder).absolute()
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is a file"
    try:
        tempfile.TemporaryFile(dir=existing).close()
    except OSError as e:
        return f"{existing} cannot be written: {e.strerror}"
    return None


# -- a set of files as one write -------------------------------------------------------------
#: The hidden folder that holds a folder's previous outputs while new ones are written.
PREVIOUS = ".previous"


def _entries(folder: Path, keep: Callable[[str], bool]) -> list[Path]:
    return [p for p in folder.iterdir() if not p.name.startswith(".") and not keep(p.name)]


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


def _put_back(folder: Path, backup: Path, keep: Callable[[str], bool]) -> None:
    """Delete what was written since the backup was made; move the backup's entries back."""
    for p in _entries(folder, keep):
        _remove(p)
    for p in backup.iterdir():
        os.replace(p, folder / p.name)
    backup.rmdir()


@contextlib.contextmanager
def replacing_outputs(
    folder: Path, keep: Callable[[str], bool] = lambda name: False
) -> Iterator[None]:
    """Write a new set of outputs into ``folder``: the old set stays until the block ends whole.

    Before the block, every entry of ``folder`` (but hidden ones and those ``keep`` accepts:
    the inputs, a cache) moves into ``folder/.previous``. When the block ends, the old entries
    go (those it did not write again come back: a file of the user's stays). When it raises (a
    signal's :class:`Interrupted`, a full disk), what it wrote is deleted and the old entries
    come back, so no mix of old and new files, and no half-written one, is left. Moves are
    renames in one folder: no byte is copied, so this works on a full disk too. Signals are
    held while entries move. A ``.previous`` left by a process that was killed is put back
    first.
    """
    folder.mkdir(parents=True, exist_ok=True)
    backup = folder / PREVIOUS
    with hold_signals():
        if backup.is_dir():
            _put_back(folder, backup, keep)
        backup.mkdir()
        for p in _entries(folder, keep):
            os.replace(p, backup / p.name)
    try:
        yield
    except BaseException:
        with hold_signals():
            _put_back(folder, backup, keep)
        raise
    with hold_signals():
        for p in backup.iterdir():
            if (folder / p.name).exists():
                _remove(p)
            else:
                os.replace(p, folder / p.name)
        backup.rmdir()


# -- one writer per folder -------------------------------------------------------------------
class FolderLock:
    """``<folder>/.lock`` while a process writes the folder: its pid, host, time and command.

    :meth:`acquire` makes the file at once and whole (written to a temporary file, then
    hard-linked to its name, which fails if it exists), so two processes never both hold it.
    A lock whose process is gone (a dead pid on this host) is taken over, and :meth:`acquire`
    returns a note saying so; a live one, or one of another host, raises ``error`` with one
    line naming the holder.

    Parameters
    ----------
    folder : Path
        The folder (it must exist).
    command : str
        What the holder runs (shown to a second writer).
    flag : str
        How the folder was named to the user (``-o results/suite``), for the messages.
    error : type of Exception
        Raised for a held lock (a ``SuiteError`` in the suite).
    """

    NAME = ".lock"

    def __init__(
        self, folder: Path, command: str, flag: str, error: type[Exception] = OutputError
    ) -> None:
        self.path = Path(folder) / self.NAME
        self.command, self.flag, self.error = command, flag, error
        self.held = False

    def _record(self) -> dict[str, Any]:
        return {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "since": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "command": self.command,
        }

    def _create(self) -> bool:
        """Make the lock file whole; False when it exists."""
        with _temporary(self.path) as tmp:
            tmp.write_text(json.dumps(self._record()) + "\n")
            try:
                os.link(tmp, self.path)
            except FileExistsError:
                return False
            except OSError as e:
                if e.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.EXDEV):
                    raise
                try:  # no hard links here: exclusive creation, then the record
                    fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL)
                except FileExistsError:
                    return False
                with os.fdopen(fd, "w") as f:
                    f.write(tmp.read_text())
        self.held = True
        return True

    def holder(self) -> dict[str, Any]:
        """Return the lock's record ({} when it cannot be read)."""
        try:
            record = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}
        return record if isinstance(record, dict) else {}

    def acquire(self) -> str | None:
        """Take the lock; return a note when a stale one was taken over."""
        note = None
        for _ in range(5):
            if self._create():
                return note
            record = self.holder()
            pid, host = record.get("pid"), record.get("host")
            if host != socket.gethostname() or not isinstance(pid, int) or _alive(pid):
                raise self.error(self._held_by(record))
            note = (
                f"{self.flag}: took over the lock of pid {pid} on {host}, which is gone "
                f"(since {record.get('since', '?')}: {record.get('command', '?')})"
            )
            with contextlib.suppress(FileNotFoundError):  # another taker may be first
                os.replace(self.path, self.path.with_name(f"{self.NAME}.stale-{pid}"))
                os.remove(self.path.with_name(f"{self.NAME}.stale-{pid}"))
        raise self.error(self._held_by(self.holder()))

    def _held_by(self, record: dict[str, Any]) -> str:
        if not record:
            return (
                f"{self.flag} is locked by {self.path}, which names no process; if no other "
                "process writes the folder, delete that file."
            )
        other = record.get("host") != socket.gethostname()
        gone = (
            f" if it is gone (the lock cannot tell from here), delete {self.path};" if other else ""
        )
        return (
            f"{self.flag} is being written by pid {record.get('pid')} on {record.get('host')} "
            f"(since {record.get('since', '?')}: {record.get('command', '?')}): wait for it to "
            f"end,{gone} or choose another output folder."
        )

    def release(self) -> None:
        """Remove the lock if this process holds it."""
        if self.held and self.holder().get("pid") == os.getpid():
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()
        self.held = False

    def __enter__(self) -> FolderLock:
        note = self.acquire()
        if note:
            import sys

            print(note, file=sys.stderr, flush=True)
        return self

    def __exit__(self, *exc: object) -> None:
        with hold_signals():
            self.release()


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` runs on this machine (a zombie counts as gone)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    with contextlib.suppress(OSError):
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return fields[0] != "Z"
    return True
