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

import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.io import StopOnSignal, save_atomic, write_status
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
        interrupt a save. A training error saves no model, records ``failed`` and is raised.

        Returns
        -------
        dict
            ``run_dir``, ``model_path``, ``csv_path``, ``tensorboard_log``, ``interrupted``,
            ``status`` (``completed``, ``interrupted`` or ``failed``), ``exit_code`` (0, 128 +
            the signal number, or 1 when no checkpoint could be measured), ``history`` (the
            callback's rows), ``wall_time`` and ``embedding_time`` (seconds).
        """
        from stable_baselines3.common.callbacks import CallbackList

        cfg, cb = self.config, self.embedding_callback
        if cfg.verbose:
            print(self._announcement())
        write_status(self.run_dir, "running", pid=os.getpid())
        t0 = time.perf_counter()
        with StopOnSignal() as stop:
            try:
                self.model.learn(
                    self.n_timesteps,
                    callback=CallbackList([*self.callbacks, stop.callback()]),
                    progress_bar=cfg.progress,
                    tb_log_name=self.tb_log_name,
                )
            except KeyboardInterrupt:
                stop.request(signal.SIGINT)
            except BaseException as e:
                self._close()
                write_status(self.run_dir, "failed", reason=f"{type(e).__name__}: {e}")
                raise
            wall = time.perf_counter() - t0
            self._save()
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
            "exit_code": exit_code,
            "history": cb.history,
            "wall_time": wall,
            "embedding_time": cb.total_time,
        }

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
        return "completed", 0, None

    def _print_summary(self, wall: float, tb_dir: str | None) -> None:
        cfg, cb = self.config, self.embedding_callback
        share = 100 * cb.total_time / wall if wall > 0 else 0.0
        print(f"done in {wall:.1f} s, of which {cb.total_time:.1f} s ({share:.0f}%) embedding")
        print(f"model:       {self.model_path}")
        print(f"checkpoints: {cb.csv_path} ({len(cb.history)} rows)")
        if cfg.figures:
            print(f"figures:     {self.run_dir / 'figures'}")
        if tb_dir:
            print(f"tensorboard: tensorboard --logdir {cfg.tensorboard_log}")
