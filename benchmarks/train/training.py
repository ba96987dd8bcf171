"""A prepared run, trained: :class:`TrainingRun` and where the zoo looks for its files.

What a run guarantees (``docs/reliability.md``): SIGINT and SIGTERM stop training at the next
step; the model is then saved (atomically: a temporary file in the run folder, then
``os.replace``) with the CSV complete up to the last checkpoint, and the process exits 130 or
143. ``<run>/status.yml`` says ``running``, ``completed``, ``interrupted`` or ``failed`` (and
why); a run that crashed saves no model, and a run in which no checkpoint could be measured is
``failed`` and exits 1. The signal handling and the atomic writes are
:mod:`smembed.benchmarks.common.io`'s.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import (
    STATUS_FILE,
    Interrupted,
    StopOnSignal,
    save_atomic,
    write_status,
)
from smembed.benchmarks.train.config import TrainConfig


def zoo_params_dir(run_dir: Path, env_id: str) -> Path:
    """``<run>/<env>/``: the zoo's folder for ``config.yml``, ``args.yml``, ``vecnormalize.pkl``."""
    return run_dir / env_id.replace(":", "-").replace("/", "-")


@dataclass
class TrainingRun:
    """A prepared run: everything is built and validated, nothing is trained yet."""

    config: TrainConfig
    model: Any
    train_env: Any
    eval_env: Any
    embedding_callback: Any
    callbacks: list[Any]
    n_timesteps: int
    run_dir: Path
    tb_log_name: str
    algo_label: str

    @property
    def model_path(self) -> Path:
        """Where the final model is saved."""
        return self.run_dir / f"{self.config.env}.zip"

    def train(self) -> dict[str, Any]:
        """Train until done or until SIGINT/SIGTERM; save the model atomically; record the status.

        A signal stops training at the next step (also a ``KeyboardInterrupt`` raised inside
        training, for scripts); further signals only say that it is stopping. Signals never
        interrupt a save. A training error saves no model, records ``failed`` and is raised; so
        does a model that cannot be saved (a full disk: the error names the file). A figure
        that could not be written makes the run ``failed`` (exit code 1), with the model saved.

        Returns
        -------
        dict
            ``run_dir``, ``model_path``, ``csv_path``, ``tensorboard_log``, ``interrupted``,
            ``status`` (``completed``, ``interrupted`` or ``failed``), ``reason`` (what
            ``status.yml`` says of a stopped or failed run, else None), ``exit_code`` (0, 128 +
            the signal number, or 1 when no checkpoint could be measured or a figure was not
            written), ``history`` (the callback's rows), ``wall_time`` and ``embedding_time``
            (seconds).
        """
        cfg, cb = self.config, self.embedding_callback
        if cfg.verbose:
            print(self._announcement())
        t0 = time.perf_counter()
        with StopOnSignal() as stop:
            try:
                write_status(self.run_dir, "running", pid=os.getpid())
                self._learn(stop)
                wall = time.perf_counter() - t0
                self._save()
            except BaseException as e:
                self._close()
                record_stop(self.run_dir, e)
                raise
            self._close()
            status, exit_code, reason = self._outcome(stop.signum)
            write_status(self.run_dir, status, reason=reason, model=self.model_path.name)
        tb_dir = getattr(self.model.logger, "dir", None) if cfg.tensorboard_log else None
        if cfg.verbose:
            if stop.signum is not None:
                print("stopped: the model is saved; the CSV is complete up to the last checkpoint")
            self._print_summary(wall, tb_dir)
        return {
            "run_dir": self.run_dir,
            "model_path": self.model_path,
            "csv_path": cb.csv_path,
            "tensorboard_log": tb_dir,
            "interrupted": stop.signum is not None,
            "status": status,
            "reason": reason,
            "exit_code": exit_code,
            "history": cb.history,
            "wall_time": wall,
            "embedding_time": cb.total_time,
        }

    def _learn(self, stop: StopOnSignal) -> None:
        """Run ``model.learn`` until done or stopped (a ``KeyboardInterrupt`` in it is SIGINT)."""
        from stable_baselines3.common.callbacks import CallbackList

        try:
            self.model.learn(
                self.n_timesteps,
                callback=CallbackList([*self.callbacks, stop.callback()]),
                progress_bar=self.config.progress,
                tb_log_name=self.tb_log_name,
            )
        except KeyboardInterrupt:
            stop.request(signal.SIGINT)

    def _announcement(self) -> str:
        return (
            f"training {self.algo_label} on {self.config.env} for {self.n_timesteps:,} timesteps "
            f"-> {self.run_dir}"
        )

    def _save(self) -> None:
        """Save the model atomically, and a VecNormalize's statistics where the zoo looks."""
        save_atomic(self.model, self.model_path)
        get_normalizer = getattr(self.model, "get_vec_normalize_env", None)
        normalizer = get_normalizer() if callable(get_normalizer) else None
        if normalizer is not None:
            normalizer.save(str(zoo_params_dir(self.run_dir, self.config.env) / "vecnormalize.pkl"))

    def _close(self) -> None:
        self.train_env.close()
        self.eval_env.close()

    def _outcome(self, signum: int | None) -> tuple[str, int, str | None]:
        """``(status, exit code, reason)`` of a run whose learning returned."""
        if signum is not None:
            return "interrupted", 128 + signum, f"stopped by {signal.Signals(signum).name}"
        cb = self.embedding_callback
        if not cb.history or cb.n_failed == len(cb.history):
            first = next((r["warnings"] for r in cb.history if r["warnings"]), "no checkpoint ran")
            return "failed", 1, f"no checkpoint could be measured: {first}"
        unwritten = self._figure_failures()
        if unwritten:
            step, error = unwritten[0]
            more = f" (and {len(unwritten) - 1} more)" if len(unwritten) > 1 else ""
            return "failed", 1, f"cannot write the figures of step {step}{more}: {error}"
        return "completed", 0, None

    def _figure_failures(self) -> list[tuple[int, Any]]:
        """``(step, error)`` of every checkpoint whose figures could not be written."""
        writers = getattr(self.embedding_callback, "writers", [])
        return [f for w in writers for f in getattr(w, "failed", [])]

    def _print_summary(self, wall: float, tb_dir: str | None) -> None:
        """Print the closing lines: only files that exist are listed."""
        cfg, cb = self.config, self.embedding_callback
        share = 100 * cb.total_time / wall if wall > 0 else 0.0
        print(f"done in {wall:.1f} s, of which {cb.total_time:.1f} s ({share:.0f}%) embedding")
        if self.model_path.is_file():
            print(f"model:       {self.model_path}")
        if cb.csv_path is not None and Path(cb.csv_path).is_file():
            print(f"checkpoints: {cb.csv_path} ({len(cb.history)} rows)")
        figures = self.run_dir / "figures"
        drawn = sorted(figures.glob("*.png")) if cfg.figures and figures.is_dir() else []
        if drawn:
            print(f"figures:     {figures} ({len(drawn)} files)")
        elif cfg.figures:
            print("figures:     none written")
        if tb_dir and Path(tb_dir).is_dir():
            print(f"tensorboard: tensorboard --logdir {shlex.quote(str(cfg.tensorboard_log))}")


def _reason(error: BaseException) -> str:
    """``status.yml``'s reason for a run that raised (a refused write names its file)."""
    if isinstance(error, OSError) and error.filename:
        return f"cannot write {error.filename}: {error.strerror or error}"
    return f"{type(error).__name__}: {error}"


def record_stop(run_dir: Path, error: BaseException, before: str | None = None) -> None:
    """Write ``status.yml`` for a run that ``error`` ended (``interrupted`` or ``failed``).

    A signal's :class:`Interrupted` gets a note saying where the record is. Best effort: on a
    full disk the record itself may not fit, and the error that ended the run is what is said.
    """
    if isinstance(error, Interrupted):
        when = f" before {before}" if before else ""
        status, reason = "interrupted", f"stopped by {error.name}{when}"
        error.notes.append(f"{when.strip() or 'while training'}: {run_dir / STATUS_FILE} says so")
    else:
        status, reason = "failed", _reason(error)
    with contextlib.suppress(OSError):
        write_status(run_dir, status, reason=reason)
