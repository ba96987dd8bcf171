"""How every long command stops on SIGINT and SIGTERM: :class:`StopOnSignal`, :class:`Interrupted`.

A command runs inside *scopes* of :class:`StopOnSignal`, innermost last:

- a **stop-at-the-next-step** scope (the default) only records the signal: training's loop
  and the suite's trial loop poll :attr:`StopOnSignal.signum`, save what they have and return,
  so no save, CSV row or status write is ever cut in half;
- a **stop-now** scope (``raises=True``) raises :class:`Interrupted` where the program is
  when the signal comes (start-up, imports, building envs, drawing a report), except inside
  :func:`hold_signals`, which delays it to the end of the block (a write that must be whole);
- a **whole** scope (``whole=True``, which also raises) ends everything inside it: a
  stop-at-the-next-step scope that recorded a signal raises :class:`Interrupted` as it closes,
  so that the code after it (the next seed of a reproduction, its summary) never runs.

``smembed``'s dispatcher (:mod:`smembed.benchmarks.cli`) puts every long command in a stop-now
scope (``reproduce`` and ``bench`` in a whole one), catches :class:`Interrupted` and exits
``128 + signal`` (130, 143) with one line. :func:`init_ray` starts Ray with the signals held
and without Ray's own SIGTERM handlers (which would ``sys.exit(15)`` in the middle of its
start-up and leave its processes running).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

#: The scopes entered in the main thread, innermost last.
_SCOPES: list[StopOnSignal] = []


class Interrupted(BaseException):
    """SIGINT or SIGTERM ended a command; the exit status is ``128 + signum``.

    A ``BaseException``, as ``KeyboardInterrupt`` is, so that no ``except Exception`` takes it
    for an error of the work it stops. ``notes`` say what was kept and what was not; code it
    passes through may add one.
    """

    def __init__(self, signum: int, note: str | None = None) -> None:
        super().__init__(signum)
        self.signum = int(signum)
        self.notes: list[str] = [note] if note else []

    @property
    def name(self) -> str:
        """``SIGINT`` or ``SIGTERM``."""
        return signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        """``128 + signum``: 130 for SIGINT, 143 for SIGTERM (the shell's convention)."""
        return 128 + self.signum

    def line(self) -> str:
        """Return what the command prints: ``stopped by SIGTERM; <note>; <note>``."""
        return "; ".join([f"stopped by {self.name}", *self.notes])


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


class StopOnSignal:
    """While active, SIGINT and SIGTERM stop the work: at the next step, or at once.

    Parameters
    ----------
    doing, again : str
        What the first signal, and each further one, is said to do (one line on stderr).
    raises : bool, default=False
        Raise :class:`Interrupted` at once (outside :func:`hold_signals`) instead of only
        recording the signal.
    whole : bool, default=False
        Also end the work of every stop-at-the-next-step scope inside this one: when such a
        scope closes after a signal, it raises :class:`Interrupted` (implies ``raises``).

    Notes
    -----
    Outside the main thread (where Python cannot install handlers) a scope does nothing.
    :meth:`callback` is the SB3 callback that returns False once a stop was asked for.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(
        self,
        doing: str = "stopping at the next step and saving",
        again: str = "already stopping; the save is not interrupted",
        *,
        raises: bool = False,
        whole: bool = False,
    ) -> None:
        self.signum: int | None = None
        self.raises, self.whole = raises or whole, whole
        self._previous: dict[int, Any] = {}
        self._doing, self._again = doing, again
        self._held = 0
        self._raised = False
        self._outer: StopOnSignal | None = None
        self._entered = False

    @staticmethod
    def current() -> StopOnSignal | None:
        """Return the innermost active scope of the main thread (None outside every scope)."""
        return _SCOPES[-1] if _SCOPES else None

    def _inside_whole(self) -> bool:
        outer = self._outer
        while outer is not None:
            if outer.whole:
                return True
            outer = outer._outer
        return False

    def request(self, signum: int) -> None:
        """Ask to stop (the first signal's number is kept); say so on stderr.

        The first signal is said by a stop-at-the-next-step scope only when no scope around
        it ends the command (that one says how it ended); a stop-now scope's first signal is
        said by whoever catches the :class:`Interrupted` it raises.
        """
        first = self.signum is None
        if first:
            self.signum = signum
            if self.raises or self._inside_whole():
                return
        print(
            f"{signal.Signals(signum).name}: {self._doing if first else self._again}",
            file=sys.stderr,
            flush=True,
        )

    def _handle(self, signum: int, frame: Any) -> None:
        self.request(signum)
        self._raise_if_due()

    def _raise_if_due(self) -> None:
        if self.raises and self.signum is not None and not self._held and not self._raised:
            self._raised = True
            raise Interrupted(self.signum)

    @contextlib.contextmanager
    def hold(self) -> Iterator[StopOnSignal]:
        """Delay this scope's :class:`Interrupted` to the end of the block (if it raises)."""
        self._held += 1
        try:
            yield self
        finally:
            self._held -= 1
        self._raise_if_due()

    def __enter__(self) -> StopOnSignal:
        if _main_thread():
            self._outer = self.current()
            _SCOPES.append(self)
            self._entered = True
        self.install()
        return self

    def install(self) -> None:
        """Put the handlers (back) in place.

        Call it again after a library that installs its own (Ray's core worker does, for
        SIGTERM); the handlers restored on exit stay those found first.
        """
        if _main_thread():
            for signum in self.SIGNALS:
                previous = signal.signal(signum, self._handle)
                self._previous.setdefault(signum, previous)

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)
        self._previous.clear()
        if not self._entered:
            return
        _SCOPES.remove(self)
        self._entered = False
        # a signal this scope recorded, and acted on, ends the work of a whole scope around it
        if self.signum is not None and not self.raises and exc_type is None:
            whole = self._outer
            while whole is not None and not whole.whole:
                whole = whole._outer
            if whole is not None:
                whole.signum, whole._raised = self.signum, True
                raise Interrupted(self.signum)

    def callback(self) -> Any:
        """Return an SB3 callback whose ``_on_step`` is False once a stop was asked for."""
        from stable_baselines3.common.callbacks import BaseCallback

        stop = self

        class _Stop(BaseCallback):
            def _on_step(self) -> bool:
                return stop.signum is None

        return _Stop()


@contextlib.contextmanager
def hold_signals() -> Iterator[None]:
    """Delay the innermost stop-now scope's :class:`Interrupted` to the end of the block.

    For a few writes that belong together (a folder's files, a transaction's moves): a
    signal during them is acted on once they are all done. Without a stop-now scope, nothing.
    """
    scope = StopOnSignal.current()
    if scope is None or not scope.raises:
        yield
        return
    with scope.hold():
        yield


@contextlib.contextmanager
def _without_ray_sigterm_handlers() -> Iterator[None]:
    """Keep Ray from installing its SIGTERM handlers while it starts.

    ``ray.init`` sets one that calls ``sys.exit(15)`` and its head node one that kills its
    processes and exits 1; either, met in the middle of the start-up, ends the driver with
    Ray's processes (``ray::DashboardAgent``, ``raylet``) still running. Both go through
    ``ray._private.utils.set_sigterm_handler``; while this block runs, that does nothing (a
    Ray without it starts as before).
    """
    try:
        import ray._private.utils as ray_utils
    except ImportError:  # pragma: no cover - another Ray layout: its handlers stay
        yield
        return
    original = getattr(ray_utils, "set_sigterm_handler", None)
    if original is None:  # pragma: no cover
        yield
        return
    ray_utils.set_sigterm_handler = lambda handler: None
    try:
        yield
    finally:
        ray_utils.set_sigterm_handler = original


def init_ray(**kwargs: Any) -> Any:
    """``ray.init(**kwargs)`` that a signal cannot cut in half; return Ray.

    The signals are held while Ray starts and Ray's own SIGTERM handlers are kept out
    (:func:`_without_ray_sigterm_handlers`): a signal during the start-up is acted on once Ray
    is up, and Ray is then shut down before :class:`Interrupted` goes on (in a
    stop-at-the-next-step scope the signal is recorded, and the caller shuts Ray down).
    """
    import ray

    try:
        with hold_signals(), _without_ray_sigterm_handlers():
            ray.init(**kwargs)
    except Interrupted:
        ray.shutdown()
        raise
    return ray
