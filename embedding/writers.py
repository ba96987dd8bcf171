"""Where a checkpoint goes: the CSV, TensorBoard, the figures and the console, each a part.

:class:`~smembed.embedding.callback.SensorimotorEmbeddingCallback` measures; after each
checkpoint it calls its writers, as SB3's ``EventCallback`` calls its child callback (the
writers are SB3 callbacks in a ``CallbackList``). Each writer gets one :class:`Checkpoint` in
:meth:`CheckpointWriter.write` and finishes in :meth:`CheckpointWriter.close` (training end),
so each can be used and tested alone: ``CsvWriter(path).write(checkpoint)``.

- :class:`CsvWriter`: one row per checkpoint, flushed at once (:data:`CSV_COLUMNS`).
- :class:`TensorBoardWriter`: the scalars, a warning that makes a number meaningless as text,
  the config and the hparams, and the chart of the paper's error, the graded error, coverage
  and quality (one colour per line: :func:`embedding.tensorboard.log_chart`).
- :class:`FigureWriter`: the figures, drawn in a background process
  (:mod:`embedding.figure_worker`) or in line.
- :class:`ConsoleWriter`: a row per checkpoint (both errors and coverage) and a summary line.

Warnings that make a checkpoint's number meaningless (:func:`meaningless`) reach the console
as a :class:`MeaninglessMeasurementWarning` (Python shows each distinct one once) and
TensorBoard as text, whatever the verbosity.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from smembed.embedding.mds import N_SPECTRUM
from smembed.embedding.pipeline import MEASURES, EmbeddingReport

__all__ = [
    "CSV_COLUMNS",
    "Checkpoint",
    "CheckpointWriter",
    "ConsoleWriter",
    "CsvWriter",
    "FigureWriter",
    "MeaninglessMeasurementWarning",
    "RowWriter",
    "TensorBoardWriter",
    "meaningless",
]

#: Columns of ``embedding.csv``, in order (``weight_1`` .. ``weight_<N_SPECTRUM>`` follow): the
#: paper's error, then every :data:`embedding.report.MEASURES` entry (coverage,
#: error_reached, aliased_share, graded_error), then policy quality.
CSV_COLUMNS = (
    "checkpoint",
    "timesteps",
    "procrustes_error",
    *(m.name for m in MEASURES),
    "success_rate",
    "mean_length",
    "mean_score",
    "optimality",
    "negative_share",
    "n_points",
    "eval_time",
    "warnings",
)

#: Seconds :meth:`FigureWriter.close` waits for the figures still being drawn (then warns).
CLOSE_TIMEOUT = 600.0

#: Beginnings of the warnings after which a checkpoint's error says nothing about the policy.
MEANINGLESS = ("all trajectories identical", "embedding failed", "all ballistic actions identical")

#: The console's line saying which error is which.
LEGEND = (
    "error: the paper's; graded: erp-cut's; coverage: starts reaching the goal (read errors "
    "beside it)"
)


class MeaninglessMeasurementWarning(UserWarning):
    """A checkpoint's error is meaningless (identical trajectories, a failed measurement)."""


def meaningless(notes: list[str]) -> list[str]:
    """Return the notes of ``notes`` that make the measurement meaningless (:data:`MEANINGLESS`)."""
    return [n for n in notes if n.startswith(MEANINGLESS)]


@dataclass
class Checkpoint:
    """One measured checkpoint, as the writers receive it."""

    row: dict[str, Any]
    """The CSV row (:data:`CSV_COLUMNS` and ``weight_<i>``)."""
    report: EmbeddingReport | None
    """None when the measurement failed."""
    notes: list[str]
    history: list[dict[str, Any]] = field(default_factory=list)
    """Every row so far, this one last (for the error-against-quality figure)."""
    final: bool = False
    """Measured at training end."""
    replaces: bool = False
    """It replaces the previous row, measured at the same step before the policy changed."""

    @property
    def step(self) -> int:
        """The checkpoint's ``timesteps``."""
        return int(self.row["timesteps"])


class CheckpointWriter(BaseCallback):
    """One output of the embedding callback; a child SB3 callback called after each checkpoint.

    Subclasses implement :meth:`write` (and :meth:`close` when something must be finished at
    training end). Used alone, call them directly.
    """

    def __init__(self) -> None:
        super().__init__(verbose=0)
        self.source: Any = None
        """The measuring callback (its ``last_checkpoint`` is written on each event)."""

    def write(self, checkpoint: Checkpoint) -> None:
        """Write one checkpoint."""
        raise NotImplementedError

    def close(self) -> None:
        """Finish (training end): nothing to do by default."""

    def write_quality(self, row: dict[str, Any]) -> None:
        """Write a quality-only row (a policy snapshot whose quality alone was measured).

        Only :class:`~embedding.reading.LevelReadingCallback` makes such rows; by default they
        are not written (the CSV, TensorBoard, the figures and the console show checkpoints).
        """

    def _on_step(self) -> bool:
        checkpoint = getattr(self.source, "last_checkpoint", None)
        if checkpoint is not None:
            self.write(checkpoint)
        return True

    def _on_training_end(self) -> None:
        self.close()

    def _logger(self) -> Any:
        model = getattr(self, "model", None)  # set by init_callback; a writer used alone has none
        return None if model is None else model.logger


class RowWriter(CheckpointWriter):
    """Hand every row, checkpoint or quality-only, to a function (the geometry suite's sink).

    >>> rows = []
    >>> w = RowWriter(rows.append)
    >>> w.write_quality({"checkpoint": 3, "timesteps": 300})
    >>> rows
    [{'checkpoint': 3, 'timesteps': 300}]
    """

    def __init__(self, emit: Any) -> None:
        super().__init__()
        self.emit = emit

    def write(self, checkpoint: Checkpoint) -> None:
        """Hand ``checkpoint.row`` on."""
        self.emit(checkpoint.row)

    def write_quality(self, row: dict[str, Any]) -> None:
        """Hand the quality-only row on."""
        self.emit(row)


class CsvWriter(CheckpointWriter):
    """Append each checkpoint to ``path`` (created with its header; flushed at once)."""

    def __init__(self, path: str | Path | None = None) -> None:
        super().__init__()
        self.path = None if path is None else Path(path)

    def write(self, checkpoint: Checkpoint) -> None:
        """Append ``checkpoint.row`` (or rewrite the file when the row replaces the last one)."""
        if self.path is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if checkpoint.replaces:  # one row per timestep: write the history anew, atomically
            tmp = self.path.with_name(f".{self.path.name}.tmp")
            try:
                self._write_rows(tmp, checkpoint.history, "w")
            except OSError as e:
                tmp.unlink(missing_ok=True)
                raise type(e)(e.errno, e.strerror or str(e), str(self.path)) from e
            os.replace(tmp, self.path)
            return
        self._write_rows(self.path, [checkpoint.row], "a")

    @staticmethod
    def _write_rows(path: Path, rows: list[dict[str, Any]], mode: str) -> None:
        columns = [
            *CSV_COLUMNS[:-1],
            *(f"weight_{i}" for i in range(1, N_SPECTRUM + 1)),
            CSV_COLUMNS[-1],
        ]
        new = mode == "w" or not path.exists()
        text = io.StringIO(newline="")
        writer = csv.DictWriter(text, fieldnames=columns, extrasaction="ignore")
        if new:
            writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})
        # whole rows or none: a write the disk refuses is cut off again, and names the file
        data = memoryview(text.getvalue().encode("utf-8"))
        with open(path, mode + "b", buffering=0) as f:
            end = os.fstat(f.fileno()).st_size
            try:
                while data:
                    data = data[f.write(data) :]
            except OSError as e:
                with contextlib.suppress(OSError):
                    f.truncate(end)
                raise type(e)(e.errno, e.strerror or str(e), str(path)) from e


class TensorBoardWriter(CheckpointWriter):
    """Scalars through the SB3 logger, dumped at the checkpoint's step; config and hparams.

    Parameters
    ----------
    logger : stable_baselines3.common.logger.Logger, optional
        Default: the model's (set when the callback is initialised).
    config : callable, optional
        Returns the run's settings (config text at training start, hparams at the end).
    """

    def __init__(self, logger: Any = None, config: Any = None) -> None:
        super().__init__()
        self._given_logger = logger
        self.config = config

    def _logger(self) -> Any:
        return self._given_logger if self._given_logger is not None else super()._logger()

    def _on_training_start(self) -> None:
        from smembed.embedding.tensorboard import log_config

        logger = self._logger()
        if logger is not None and self.config is not None:
            log_config(logger, self.config(), int(self.num_timesteps))

    def write(self, checkpoint: Checkpoint) -> None:
        """Record the report's scalars (or the failure), the eval time and the warnings; dump."""
        from smembed.embedding.tensorboard import log_chart, log_text

        logger = self._logger()
        if logger is None:
            return
        report, row = checkpoint.report, checkpoint.row
        if report is not None:
            for key, value in report.to_dict().items():
                if not key.startswith("time/"):
                    logger.record(key, value)
        else:
            logger.record("embedding/procrustes_error", row["procrustes_error"])
            logger.record("embedding/failed", 1.0)
        logger.record("embedding/eval_time", row["eval_time"])
        logger.record("embedding/n_warnings", float(len(checkpoint.notes)))
        bad = meaningless(checkpoint.notes)
        logger.record("embedding/meaningless", float(bool(bad)))
        if bad:
            log_text(logger, "embedding/warnings", "\n\n".join(bad), checkpoint.step)
        log_chart(logger, row, checkpoint.step)
        logger.dump(checkpoint.step)

    def close(self) -> None:
        """Write the hparams (the run's settings, the last checkpoint's numbers as metrics)."""
        from smembed.embedding.tensorboard import log_hparams

        logger = self._logger()
        history = getattr(self.source, "history", [])
        if logger is not None and self.config is not None and history:
            log_hparams(logger, self.config(), history, int(self.num_timesteps))


def _quality(history: list[dict[str, Any]]) -> tuple[str, list[float]]:
    for key in ("optimality", "mean_score", "success_rate"):
        values = [r.get(key) for r in history]
        if all(v is not None for v in values):
            return key, [float(v) for v in values if v is not None]
    return "success_rate", [float(r.get("success_rate") or 0.0) for r in history]


class FigureWriter(CheckpointWriter):
    """The figures of every ``freq``-th checkpoint and of the last one, PNG and TensorBoard.

    Parameters
    ----------
    folder : str or Path, optional
        Where the PNG files go (None: TensorBoard only).
    freq : int, default=5
        Draw checkpoints 0, ``freq``, ``2 * freq``, ... and the last one (at :meth:`close`).
    background : bool, default=True
        Draw in a second process (:class:`embedding.figure_worker.FigureWorker`) so training
        does not wait; :meth:`close` waits until all are written. False: draw in line.
    logger : optional
        As :class:`TensorBoardWriter`'s.
    """

    def __init__(
        self,
        folder: str | Path | None = None,
        freq: int = 5,
        *,
        background: bool = True,
        logger: Any = None,
    ) -> None:
        super().__init__()
        self.folder = None if folder is None else Path(folder)
        self.freq = int(freq)
        self.background = background
        self._given_logger = logger
        self._worker: Any = None
        self._last: Checkpoint | None = None
        self._drawn_step: int | None = None
        self.drawn: list[int] = []
        """Steps whose figures were written (in the order they were finished)."""
        self.failed: list[tuple[int, BaseException]] = []
        """Steps whose figures could not be drawn or written (a full disk), with the error."""

    def _logger(self) -> Any:
        return self._given_logger if self._given_logger is not None else super()._logger()

    def _init_callback(self) -> None:
        # Start the worker when training is set up: it imports matplotlib while the first
        # checkpoint is measured, so it is ready when that checkpoint's figures come.
        if self.background and self._worker is None:
            self._start_worker()

    def _start_worker(self) -> None:
        from smembed.embedding.figure_worker import FigureWorker

        try:
            self._worker = FigureWorker()
        except OSError as e:  # no second process here: draw in line instead
            warnings.warn(
                f"figures drawn in line: the figure worker did not start ({e})", stacklevel=3
            )
            self.background = False

    def write(self, checkpoint: Checkpoint) -> None:
        """Draw this checkpoint if it is due (every ``freq``-th, or ``final``)."""
        self._publish()
        if checkpoint.report is None:
            return
        self._last = checkpoint
        index = int(checkpoint.row["checkpoint"])
        if checkpoint.final or index % self.freq == 0:
            self._draw(checkpoint)

    def close(self) -> None:
        """Draw the last checkpoint if it was not, and wait until every figure is written."""
        if self._last is not None and self._drawn_step != self._last.step:
            self._draw(self._last)
        if self._worker is not None:
            self._publish(self._worker.close(timeout=CLOSE_TIMEOUT))
            self._worker = None

    def _draw(self, checkpoint: Checkpoint) -> None:
        from smembed.embedding.figure_worker import FigureJob, draw_checkpoint

        report = checkpoint.report
        assert report is not None
        name, quality = _quality(checkpoint.history)
        job = FigureJob(
            step=checkpoint.step,
            poses=report.poses,
            aligned_points=report.aligned_points,
            weights=report.weights,
            method=report.method,
            procrustes_error=report.procrustes_error,
            history_steps=[r["timesteps"] for r in checkpoint.history],
            history_errors=[r["procrustes_error"] for r in checkpoint.history],
            history_quality=quality,
            quality_name=name.replace("_", " "),
            folder=None if self.folder is None else str(self.folder),
            history_graded=[r.get("graded_error") for r in checkpoint.history],
            history_coverage=[r.get("coverage") for r in checkpoint.history],
        )
        self._drawn_step = checkpoint.step
        if not self.background:
            self._publish([(job.step, draw_checkpoint(job))])
            return
        if self._worker is None:
            self._start_worker()
        if self._worker is None:
            self._publish([(job.step, draw_checkpoint(job))])
            return
        self._worker.submit(job)

    def _publish(self, results: list[tuple[int, Any]] | None = None) -> None:
        """Send finished figures to TensorBoard at their own step; warn about failed ones."""
        from smembed.embedding.tensorboard import log_image

        if results is None:
            results = [] if self._worker is None else self._worker.collect()
        logger = self._logger()
        for step, figures in results:
            if isinstance(figures, BaseException):
                warnings.warn(f"figures of step {step} not drawn: {figures}", stacklevel=2)
                self.failed.append((step, figures))
                continue
            self.drawn.append(step)
            if logger is not None:
                for key, rgb in figures.items():
                    log_image(logger, f"figures/{key}", rgb, step)


class ConsoleWriter(CheckpointWriter):
    """A row per checkpoint (``verbose >= 1``) and the summary line at the end.

    The row: the paper's error, the graded error, coverage (the share of starts that reached
    the goal: the success rate when each start has one trajectory; the CSV has both),
    optimality, score and the measurement's seconds.

    Whatever ``verbose``, a warning that makes a checkpoint meaningless is shown
    (:class:`MeaninglessMeasurementWarning`), as is a failed measurement.
    """

    HEADER = (
        f"{'checkpoint':>10} {'timesteps':>10} {'error':>7} {'graded':>7} {'coverage':>8} "
        f"{'optimal':>7} {'score':>7} {'eval s':>6}"
    )

    def __init__(self, verbose: int = 1) -> None:
        super().__init__()
        self.verbose = verbose
        self._printed = 0

    def write(self, checkpoint: Checkpoint) -> None:
        """Print the row (header and legend first); warn about a meaningless number."""
        row = checkpoint.row
        if self.verbose:
            if not self._printed:
                print(LEGEND)
                print(self.HEADER)
            self._printed += 1
            print(
                f"{row['checkpoint']:>10} {row['timesteps']:>10} {_fmt(row['procrustes_error'])} "
                f"{_fmt(row.get('graded_error'))} {_fmt(row.get('coverage'), 8)} "
                f"{_fmt(row['optimality'])} {_fmt(row['mean_score'])} {row['eval_time']:6.2f}"
            )
        for note in meaningless(checkpoint.notes):
            warnings.warn(MeaninglessMeasurementWarning(note), stacklevel=2)

    def close(self) -> None:
        """Print :func:`summary_line` of the measuring callback's history."""
        history = getattr(self.source, "history", [])
        if self.verbose and history:
            print(summary_line(history))


def summary_line(history: list[dict[str, Any]]) -> str:
    """One line, first checkpoint to last: both errors, and coverage beside them.

    >>> line = summary_line([{"procrustes_error": 0.9, "graded_error": 0.8, "coverage": 0.1},
    ...                      {"procrustes_error": 0.2, "graded_error": 0.1, "coverage": 1.0}])
    >>> line.split(": ", 1)[1]
    'error 0.900 -> 0.200, graded 0.800 -> 0.100 at coverage 0.100 -> 1.000'
    """
    first, last = history[0], history[-1]

    def pair(key: str) -> str:
        return f"{_fmt(first.get(key)).strip()} -> {_fmt(last.get(key)).strip()}"

    return (
        f"embedding, first -> last: error {pair('procrustes_error')}, graded "
        f"{pair('graded_error')} at coverage {pair('coverage')}"
    )


def _fmt(v: Any, width: int = 7) -> str:
    return f"{'-':>{width}}" if v is None or v == "" else f"{float(v):{width}.3f}"


def default_writers(
    csv_path: Path | None,
    figures: Path | None,
    *,
    log_figures: bool,
    figure_freq: int,
    background: bool,
    verbose: int,
    config: Any,
) -> list[CheckpointWriter]:
    """Return the writers of a callback with the default outputs (CSV, TensorBoard, ...)."""
    out: list[CheckpointWriter] = [CsvWriter(csv_path), TensorBoardWriter(config=config)]
    if log_figures:
        out.append(FigureWriter(figures, figure_freq, background=background))
    out.append(ConsoleWriter(verbose))
    return out
