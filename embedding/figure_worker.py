"""Drawing the callback's figures off the training path, in a second Python process.

:class:`FigureWorker` hands each checkpoint's figure data (:class:`FigureJob`: a few small
arrays) to one worker process, which draws the figures (:func:`draw_checkpoint`), writes the PNG
files itself and sends the pixels back for TensorBoard; :meth:`FigureWorker.close` waits until
every figure asked for is written. Training never waits for matplotlib, and the drawing runs on
another core.

Why a process of our own (this file run as a script, pickled frames over its stdin and stdout)
and not :mod:`concurrent.futures`: a ``ProcessPoolExecutor`` with ``spawn`` or
``forkserver`` re-imports the user's ``__main__``, which re-runs a training script written
without an ``if __name__ == "__main__"`` guard (most SB3 snippets), and ``fork`` copies a
process that holds torch's and numba's thread pools, which may deadlock the child. A thread
would hold the GIL while Agg rasterises, so drawing would still slow a Python-bound training
loop down. The worker starts in its own session, so the Ctrl-C that stops training does not kill
it: the figures asked for before the signal are still written; it exits when its stdin closes
(also when the training process dies). It runs this file by its path, not ``-m``, and gets
each job as a dict of arrays, so it imports numpy, matplotlib and ``figures.py`` beside it
(which imports nothing of ours) and not the ``smembed.embedding`` package with scipy and
scikit-learn behind it: that import took 0.6 s, most of a short run's drawing budget.

:func:`draw_checkpoint` is also what the callback calls directly with ``background=False``, so
both ways draw the same pixels.
"""

from __future__ import annotations

import os
import pickle
import struct
import subprocess
import sys
import threading
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import numpy.typing as npt

__all__ = ["FigureJob", "FigureWorker", "draw_checkpoint"]

#: Names of the figures of one checkpoint, in drawing order.
FIGURES = ("embedding", "scree", "error_vs_quality")


@dataclass
class FigureJob:
    """What the figures of one checkpoint are drawn from (picklable, small)."""

    step: int
    poses: npt.NDArray[np.float64]
    aligned_points: npt.NDArray[np.float64]
    weights: npt.NDArray[np.float64]
    method: str
    procrustes_error: float
    history_steps: list[float]
    history_errors: list[float]
    history_quality: list[float]
    quality_name: str
    folder: str | None
    """Where the PNG files go (None: TensorBoard only)."""
    history_graded: list[float | None] = field(default_factory=list)
    """The graded error per checkpoint (empty: not drawn)."""
    history_coverage: list[float | None] = field(default_factory=list)
    """The share of starts that reached the goal per checkpoint (empty: not drawn)."""


def _figures() -> Any:
    """Return the figures module: ours in the package, or ``figures.py`` beside this file."""
    if __package__:
        from smembed.embedding import figures

        return figures
    if "_smembed_figures" not in sys.modules:  # the worker: figures.py beside this file, alone
        import importlib.util

        spec = importlib.util.spec_from_file_location(
            "_smembed_figures", Path(__file__).with_name("figures.py")
        )
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules["_smembed_figures"] = module
        spec.loader.exec_module(module)
    return sys.modules["_smembed_figures"]


def draw_checkpoint(job: FigureJob | dict[str, Any]) -> dict[str, npt.NDArray[np.uint8]]:
    """Draw the three figures of ``job``, write their PNG files, return their pixels.

    Files under ``job.folder``: ``embedding.png``, ``scree.png``, ``error_vs_quality.png`` (the
    latest) and ``embedding_<step>.png`` (one per drawn checkpoint).
    """
    f = _figures()
    embedding_figure, error_quality_figure = f.embedding_figure, f.error_quality_figure
    render_rgb, save_figure, scree_figure = f.render_rgb, f.save_figure, f.scree_figure
    if isinstance(job, dict):
        job = FigureJob(**job)

    figs = {
        "embedding": embedding_figure(
            job.poses,
            job.aligned_points,
            title=f"step {job.step}: Procrustes error {job.procrustes_error:.3f}",
        ),
        "scree": scree_figure({job.method: job.weights}, title=f"step {job.step}"),
        "error_vs_quality": error_quality_figure(
            job.history_steps,
            job.history_errors,
            job.history_quality,
            quality_name=job.quality_name,
            title=f"step {job.step}: the paper's error, the graded error and coverage",
            graded=_series(job.history_graded, job.history_steps),
            coverage=_series(job.history_coverage, job.history_steps),
        ),
    }
    out = {}
    for key, fig in figs.items():
        rgb = render_rgb(fig)  # drawn once, for TensorBoard and the PNG files
        if job.folder is not None:
            folder = Path(job.folder)
            save_figure(rgb, folder / f"{key}.png")
            if key == "embedding":
                save_figure(rgb, folder / f"embedding_{job.step:09d}.png")
        out[key] = rgb
    return out


def _series(values: list[float | None], steps: list[float]) -> list[float] | None:
    """Return a history to draw, or None when it was not recorded (or does not fit the steps)."""
    if len(values) != len(steps) or not values:
        return None
    return [float("nan") if v is None else float(v) for v in values]


# -- the frames: 4-byte length, then a pickle --------------------------------------------------
def _send(stream: IO[bytes], obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(struct.pack("<I", len(data)) + data)
    stream.flush()


def _receive(stream: IO[bytes]) -> Any:
    head = stream.read(4)
    if len(head) < 4:
        raise EOFError
    (size,) = struct.unpack("<I", head)
    return pickle.loads(stream.read(size))


class FigureWorker:
    """One background process drawing :class:`FigureJob` s in order.

    :meth:`submit` returns at once; :meth:`collect` returns the pixels of the jobs finished so
    far, as ``(step, {name: rgb})``; :meth:`close` waits for every job, returns the rest and
    stops the process. A job that fails in the worker is reported by :meth:`close` (and
    :meth:`collect`) as ``(step, exception)``: a figure never stops training.
    """

    def __init__(self) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self._proc = subprocess.Popen(
            [sys.executable, str(Path(__file__).resolve())],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
            start_new_session=True,  # the terminal's Ctrl-C reaches training, not the drawing
        )
        self._done: list[tuple[int, Any]] = []
        self._lock = threading.Lock()
        self._pending = 0
        self._idle = threading.Condition(self._lock)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self._proc.stdout is not None
        while True:
            try:
                result = _receive(self._proc.stdout)
            except (EOFError, OSError, pickle.UnpicklingError):
                result = None
            with self._idle:
                if result is None:  # the process ended: whatever is pending is lost
                    self._done += [(-1, RuntimeError("the figure worker stopped"))] * self._pending
                    self._pending = 0
                    self._idle.notify_all()
                    return
                self._done.append(result)
                self._pending -= 1
                self._idle.notify_all()

    def submit(self, job: FigureJob) -> None:
        """Queue ``job`` (returns at once)."""
        assert self._proc.stdin is not None
        with self._idle:
            self._pending += 1
        try:
            _send(self._proc.stdin, asdict(job))  # a dict: the worker needs no smembed import
        except (BrokenPipeError, OSError) as e:
            with self._idle:
                self._pending -= 1
                self._done.append((job.step, e))

    def collect(self) -> list[tuple[int, Any]]:
        """Results finished since the last call, in submission order."""
        with self._idle:
            out, self._done = self._done, []
        return out

    def close(self, timeout: float | None = None) -> list[tuple[int, Any]]:
        """Wait for every submitted job, stop the worker, return the uncollected results."""
        with self._idle:
            done = self._idle.wait_for(lambda: self._pending == 0, timeout=timeout)
            if not done:  # a drawing hangs: report the rest as lost, not wait forever
                self._done += [(-1, TimeoutError(f"not drawn within {timeout} s"))] * self._pending
                self._pending = 0
        if self._proc.stdin is not None and not self._proc.stdin.closed:
            try:
                self._proc.stdin.close()
            except OSError:
                pass
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
        self._reader.join(timeout=10)
        return self.collect()


def _main() -> None:
    """Run the worker: draw every job read from stdin, answer on stdout, until stdin closes."""
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # nothing else may write into the frames
    f = _figures()  # warm up while training starts: matplotlib, OpenCV, the font cache
    f.render_rgb(f.scree_figure({"": [1.0, 0.0]}, title="warm-up"))
    import cv2  # noqa: F401  (save_figure's)

    while True:
        try:
            job = _receive(stdin)
        except EOFError:
            return
        try:
            result: Any = draw_checkpoint(job)
        except Exception as e:  # reported to the training process, which warns
            result = RuntimeError(f"{type(e).__name__}: {e}")
        _send(stdout, (job["step"], result))


if __name__ == "__main__":
    _main()
