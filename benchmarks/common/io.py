"""Writes that a signal or a crash cannot cut in half, shared by ``train`` and ``suite``.

:class:`StopOnSignal` turns SIGINT and SIGTERM into a request to stop at the next step (the
handler only records the signal, so no save or table write is cut in half). :func:`save_atomic`,
:func:`write_status`, :func:`write_csv_atomic` and :func:`write_text_atomic` write a temporary
file in the target's folder and ``os.replace`` it over the target (the model and the tables are
fsynced first): a reader, or a crash, sees the old file or the complete new one.
:data:`STATUS_FILE` is the name of a run's status record (``docs/reliability.md``).
"""

from __future__ import annotations

import contextlib
import csv
import os
import signal
import sys
import tempfile
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

STATUS_FILE = "status.yml"


class StopOnSignal:
    """While active, SIGINT and SIGTERM ask training to stop at the next step; nothing raises.

    Because the handler only records the signal, no save, CSV row or status write is ever cut
    in half by a second Ctrl-C. Outside the main thread (where Python cannot install handlers)
    it does nothing. :meth:`callback` is the SB3 callback that returns False once asked.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(
        self,
        doing: str = "stopping at the next step and saving",
        again: str = "already stopping; the save is not interrupted",
    ) -> None:
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}
        self._doing, self._again = doing, again

    def request(self, signum: int) -> None:
        """Ask to stop (the first signal's number is kept); say so on stderr."""
        if self.signum is None:
            self.signum = signum
            what = self._doing
        else:
            what = self._again
        print(f"{signal.Signals(signum).name}: {what}", file=sys.stderr, flush=True)

    def _handle(self, signum: int, frame: Any) -> None:
        self.request(signum)

    def __enter__(self) -> StopOnSignal:
        self.install()
        return self

    def install(self) -> None:
        """Put the handlers (back) in place.

        Call it again after a library that installs its own (Ray's core worker does, for
        SIGTERM); the handlers restored on exit stay those found first.
        """
        import threading

        if threading.current_thread() is threading.main_thread():
            for signum in self.SIGNALS:
                previous = signal.signal(signum, self._handle)
                self._previous.setdefault(signum, previous)

    def __exit__(self, *exc: object) -> None:
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)

    def callback(self) -> Any:
        """Return an SB3 callback whose ``_on_step`` is False once a stop was asked for."""
        from stable_baselines3.common.callbacks import BaseCallback

        stop = self

        class _Stop(BaseCallback):
            def _on_step(self) -> bool:
                return stop.signum is None

        return _Stop()


def save_atomic(model: Any, path: Path) -> None:
    """``model.save`` to a temporary file in ``path``'s folder, then ``os.replace`` it.

    A reader sees the old file or the complete new one, never a half-written zip.
    """
    # The suffix is .zip, so savers that append one to other names (SB3's) write to ``tmp``.
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.tmp.", suffix=".zip")
    os.close(fd)
    try:
        model.save(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)


def write_status(run_dir: Path, status: str, **fields: Any) -> None:
    """Write ``<run_dir>/status.yml`` atomically: ``status``, the time, and ``fields``."""
    import yaml

    record = {"status": status, "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **fields}
    fd, tmp = tempfile.mkstemp(dir=run_dir, prefix=".status.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        yaml.safe_dump(_yaml_safe(record), f, sort_keys=False)
    os.replace(tmp, run_dir / STATUS_FILE)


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
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(columns), extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_text_atomic(path: Path, text: str) -> None:
    """``path.write_text(text)`` through a temporary file and ``os.replace``."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
