"""``SensorimotorEmbeddingCallback``: the embedding at every checkpoint of any SB3-style training.

It works with anything that calls SB3 callbacks: LSPI (one call per policy iteration), every
Stable-Baselines3 and sb3-contrib algorithm (one call per environment step of the vectorised
training env), a user's own algorithm built on ``BaseAlgorithm``.
"""

from __future__ import annotations

import csv
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from stable_baselines3.common.callbacks import BaseCallback

from smembed._checks import Int, OneOf, ParameterError, check
from smembed.embedding.landmark import LANDMARK_METHODS
from smembed.embedding.mds import N_SPECTRUM
from smembed.embedding.pipeline import MEASURES, METHODS, EmbeddingReport, _check_distance, evaluate

#: Columns of ``embedding.csv``, in order (``weight_1`` .. ``weight_<N_SPECTRUM>`` follow): the
#: paper's error, then every :data:`embedding.pipeline.MEASURES` entry (coverage,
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


class SensorimotorEmbeddingCallback(BaseCallback):
    """Run :func:`embedding.evaluate` at checkpoints and log what it finds.

    At each checkpoint (training start, every ``eval_freq`` calls, training end) it rolls the
    current policy out on ``eval_env`` from the same start poses, embeds the trajectories and
    records, then dumps at ``num_timesteps``:

    - scalars ``embedding/procrustes_error``, ``embedding/negative_share``,
      ``embedding/weight_1..k`` (scree), ``policy/success_rate``, ``policy/mean_length``,
      ``policy/mean_score``, ``policy/optimality`` (where the env knows shortest paths),
      ``embedding/eval_time`` (seconds), ``embedding/n_warnings`` and what the error is made of
      (:data:`embedding.pipeline.MEASURES`): ``policy/coverage``, ``embedding/error_reached``,
      ``embedding/aliased_share``, ``embedding/graded_error``;
    - figures, as TensorBoard images and as PNG files under ``<log_path>/figures/``: the
      embedding aligned on the ground truth with a segment to each true pose (the paper's Fig. 6),
      the scree plot, and Procrustes error against policy quality over all checkpoints so far;
    - one row per checkpoint in ``<log_path>/embedding.csv`` (flushed at once, so results
      survive an interrupted run and need no TensorBoard).

    A poor policy never stops training: what went wrong (no start reached the goal, identical
    trajectories, a degenerate distance matrix) is printed, counted in ``embedding/n_warnings``
    and written to the CSV's ``warnings`` column; a measurement that raised ``ValueError`` or
    ``LinAlgError`` is such a flagged row (counted in :attr:`n_failed`). A broken measurement is
    not: a bad setting (unknown ``distance``, fewer than ``n_components + 1`` starts) is an error
    at construction, a :class:`smembed._checks.ParameterError` at a checkpoint is raised, and so
    is any other exception.

    It measures the policy that was trained, as it was trained: the evaluation env repeats the
    training env's ``VecEnv`` wrappers (``VecNormalize``, ``VecFrameStack``,
    ``VecTransposeImage``; :mod:`embedding.eval_env`), the ``VecNormalize`` statistics are
    copied into it before every checkpoint (as SB3's ``EvalCallback`` does with
    ``sync_envs_normalization``), and its spaces are checked against the model's before
    training starts (:meth:`setup`).

    Parameters
    ----------
    eval_env : gymnasium.Env or str, optional
        Evaluation env offering the sensorimotor protocol, separate from the training env; or a
        gymnasium id (``"smembed.envs:GridWorld-v0"``) made with ``eval_env_kwargs``. None (the
        default): one more copy of the training env, rebuilt from its spec (id, keyword
        arguments, gymnasium wrappers) when training starts, which is what rl-baselines3-zoo's
        ``callback:`` YAML key needs (the zoo's ``--env-kwargs`` reach it).
    eval_env_kwargs : dict, optional
        Keyword arguments of ``gym.make`` when ``eval_env`` is an id.
    eval_freq : int, default=1
        Checkpoint every ``eval_freq`` callback calls (LSPI: policy iterations; SB3: steps of the
        vectorised env, so ``eval_freq * n_envs`` timesteps).
    starts : array-like of shape (n, d_pose), optional
        Start poses; default: ``eval_env.unwrapped.evaluation_starts(n_eval_starts)``, drawn once
        with ``seed`` so every checkpoint uses the same starts.
    n_eval_starts : int, optional
        How many default starts (None: the env's default), at least ``n_components + 1``; up
        to 100,000 and more: above
        :data:`embedding.landmark.LANDMARK_ABOVE` (3,000) starts the measurement uses landmark
        MDS (``method="auto"``), and the warnings column says so.
    method : {"auto", "full", "landmark"}, default="auto"
        Passed to :func:`embedding.evaluate`, as are ``n_landmarks`` and ``landmark_method``.
    n_landmarks : int, optional
    landmark_method : {"maxmin", "random"}, default="maxmin"
    distance : str or callable, default="dtw"
        Trajectory distance (:data:`embedding.distances.DISTANCES`; ``"dtw"`` is the paper's).
    n_components : int, default=2
    n_samples : int, default=1
        Trajectories per start (for stochastic policies or dynamics).
    aggregate : {"best", "mean"}, default="best"
    deterministic : bool, default=True
        Passed to the policy's ``predict``.
    max_steps : int, optional
        Step cap of the evaluation rollouts (default: the eval env's ``max_episode_steps``; see
        :func:`embedding.rollouts.resolve_max_steps`).
    log_path : str or Path, optional
        Run folder for ``embedding.csv`` and ``figures/``; None: the SB3 logger's folder when
        training starts (the TensorBoard run folder, or SB3's default temporary folder).
    log_figures : bool, default=True
        Make the figures (TensorBoard and PNG).
    figure_freq : int, default=5
        Draw them at every ``figure_freq``-th checkpoint (the first is checkpoint 0) and always at
        the end of training. Drawing costs more than measuring (about 0.3 s against 0.1 s per
        checkpoint on GridWorld), so 1 may take a short run's share of time well past 10%.
    eval_at_start : bool, default=True
        Also measure the untrained policy when training starts.
    seed : int, optional
        Seeds the start sample and the rollouts.
    hparams : dict, optional
        The run's settings, written to TensorBoard as text (``config``, YAML) when training
        starts and as hparams when it ends, with the final ``embedding/procrustes_error`` and
        policy quality as the hparams metrics (:mod:`embedding.tensorboard`; a custom-scalars
        layout puts error and quality on one chart). None: :meth:`run_config`.
    verbose : int, default=0
        1 prints a row per checkpoint.
    """

    def __init__(
        self,
        eval_env: Any = None,
        eval_freq: int = 1,
        *,
        eval_env_kwargs: dict[str, Any] | None = None,
        starts: npt.ArrayLike | None = None,
        n_eval_starts: int | None = None,
        distance: Any = "dtw",
        n_components: int = 2,
        n_samples: int = 1,
        aggregate: str = "best",
        deterministic: bool = True,
        max_steps: int | None = None,
        method: str = "auto",
        n_landmarks: int | None = None,
        landmark_method: str = "maxmin",
        log_path: str | Path | None = None,
        log_figures: bool = True,
        figure_freq: int = 5,
        eval_at_start: bool = True,
        seed: int | None = None,
        verbose: int = 0,
        hparams: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(verbose=verbose)
        from smembed.embedding.protocol import check_sensorimotor_env

        check("eval_freq", eval_freq, Int(low=1))
        if isinstance(eval_env, str):
            import gymnasium as gym

            eval_env = gym.make(eval_env, **(eval_env_kwargs or {}))
        elif eval_env_kwargs:
            raise ValueError("eval_env_kwargs only applies when eval_env is an env id.")
        if eval_env is not None:
            check_sensorimotor_env(eval_env)
        _check_distance(distance)
        #: The env as given (or rebuilt from the training env); ``eval_env`` is it wrapped as the
        #: training env is, once :meth:`setup` has seen the model.
        self.given_env = eval_env
        self.eval_env = eval_env
        self._setup_for: int | None = None
        self.eval_freq = int(eval_freq)
        if starts is None:
            check("n_eval_starts", n_eval_starts, Int(low=n_components + 1, none=True))
        self._starts_arg = starts
        self._n_eval_starts = n_eval_starts
        self._seed = seed
        self._n_components = n_components
        self.starts = np.zeros((0, 0))
        if eval_env is not None:
            self._draw_starts()
        check("method", method, OneOf(METHODS))
        check("landmark_method", landmark_method, OneOf(LANDMARK_METHODS))
        if max_steps is not None and (
            isinstance(max_steps, bool)
            or not isinstance(max_steps, (int, np.integer))
            or max_steps < 1
        ):
            raise ValueError(f"max_steps must be an int >= 1 or None; got {max_steps!r}.")
        self.eval_kwargs: dict[str, Any] = {
            "max_steps": max_steps,
            "distance": distance,
            "n_components": n_components,
            "n_samples": n_samples,
            "aggregate": aggregate,
            "deterministic": deterministic,
            "seed": seed,
            "method": method,
            "n_landmarks": n_landmarks,
            "landmark_method": landmark_method,
        }
        check("figure_freq", figure_freq, Int(low=1))
        self.log_figures = log_figures
        self.figure_freq = int(figure_freq)
        self._training_ended = False
        self.eval_at_start = eval_at_start
        self.history: list[dict[str, Any]] = []
        self.last_report: EmbeddingReport | None = None
        self.hparams = hparams
        self.total_time = 0.0
        self.n_failed = 0
        """Checkpoints whose measurement failed (a flagged row with no report)."""
        self._last_step: int | None = None
        self._measured_fingerprint: str | None = None
        self.log_path: Path | None
        self.csv_path: Path | None
        self.set_log_path(log_path)

    def _draw_starts(self) -> None:
        from smembed.embedding.protocol import check_sensorimotor_env

        starts, name, k = self._starts_arg, "starts", self._n_components
        if starts is None:
            name = "n_eval_starts"
            base = check_sensorimotor_env(self.given_env)
            try:
                starts = base.evaluation_starts(
                    self._n_eval_starts, rng=np.random.default_rng(self._seed)
                )
            except ParameterError as e:  # the env's own limit, said about our parameter
                raise ParameterError(name, e.must, e.got) from None
        self.starts = np.asarray(starts, dtype=np.float64)
        if self.starts.ndim != 2 or len(self.starts) <= k:
            must = f"an array of shape (n, d_pose) with n >= {k + 1} (n_components + 1)"
            if name == "n_eval_starts":  # the env gave fewer than asked for
                must = f"an int >= {k + 1} that the env can supply"
            raise ParameterError(name, must, self.starts.shape)

    def setup(self, model: Any) -> None:
        """Build the evaluation env for ``model`` and check it, before anything is trained.

        Without ``eval_env`` the training env (``model.get_env()``) is rebuilt from its spec;
        either way the env is wrapped as the training env's ``VecEnv`` wrappers wrap it, and
        its spaces must be the model's. Training start calls this; call it yourself to fail
        before a run folder exists.

        Raises
        ------
        ValueError
            The spaces differ (naming both), the training env cannot be rebuilt or mirrored, or
            the env lacks the sensorimotor protocol.
        """
        from smembed.embedding.eval_env import check_spaces, env_from_training, mirror_vec_wrappers
        from smembed.embedding.protocol import check_sensorimotor_env

        if self._setup_for == id(model):
            return
        get_env = getattr(model, "get_env", None)
        training_env = get_env() if callable(get_env) else None
        if self.given_env is None:
            if training_env is None:
                raise ValueError("eval_env is None and the model has no env to rebuild; pass one.")
            self.given_env = env_from_training(training_env)
            check_sensorimotor_env(self.given_env)
            self._draw_starts()
        env = self.given_env
        if training_env is not None:
            env = mirror_vec_wrappers(env, training_env)
        check_spaces(env, model)
        self.eval_env = env
        self._setup_for = id(model)

    def run_config(self) -> dict[str, Any]:
        """Return the run's settings for TensorBoard: ``hparams`` if given, else the model's.

        Without ``hparams``: the algorithm's class, the env id and the model's scalar
        hyperparameters among the common ones (``gamma``, ``learning_rate``, ``n_steps``, ...).
        """
        if self.hparams is not None:
            return dict(self.hparams)
        from smembed.embedding.tensorboard import model_hparams

        return model_hparams(self.model, self.given_env)

    def set_log_path(self, log_path: str | Path | None) -> None:
        """Change the run folder (before training starts)."""
        self.log_path = None if log_path is None else Path(log_path)
        self.csv_path = None if self.log_path is None else _free_csv_path(self.log_path)

    # -- SB3 hooks -----------------------------------------------------------------------------
    def _init_callback(self) -> None:
        self.setup(self.model)

    def _on_training_start(self) -> None:
        from smembed.embedding.tensorboard import log_config

        if self.log_path is None and self.logger is not None and self.logger.get_dir():
            self.set_log_path(self.logger.get_dir())
        log_config(self.logger, self.run_config(), int(self.num_timesteps))
        if self.eval_at_start:
            self.checkpoint()

    def _on_step(self) -> bool:
        if self.n_calls % self.eval_freq == 0:
            self.checkpoint()
        return True

    def _on_training_end(self) -> None:
        from smembed.embedding.tensorboard import log_hparams

        self._measure_final()
        log_hparams(self.logger, self.run_config(), self.history, int(self.num_timesteps))

    def _measure_final(self) -> None:
        # The final policy is always measured and drawn. SB3 algorithms update after the last
        # callback call of a rollout (PPO's epochs, DQN's gradient steps), so "this step was
        # just measured" is not enough: the parameters must be the ones that were measured.
        self._training_ended = True
        same = self._last_step == int(self.num_timesteps) and self.last_report is not None
        if same and self._fingerprint() == self._measured_fingerprint:
            if self.log_figures and (len(self.history) - 1) % self.figure_freq != 0:
                assert self.last_report is not None
                self._figures(self.last_report, int(self.num_timesteps))
                self.logger.dump(int(self.num_timesteps))
            return
        self.checkpoint(force=True)

    def _fingerprint(self) -> str | None:
        """Digest of the policy's parameters (None when the model has no torch policy)."""
        import hashlib

        policy = getattr(self.model, "policy", None)
        state = getattr(policy, "state_dict", None)
        if state is None:
            return None
        digest = hashlib.blake2b(digest_size=16)
        for name, tensor in sorted(state().items()):
            digest.update(name.encode())
            digest.update(tensor.detach().cpu().numpy().tobytes())
        return digest.hexdigest()

    # -- the measurement -----------------------------------------------------------------------
    def checkpoint(self, force: bool = False) -> EmbeddingReport | None:
        """Measure the current policy now and log it.

        Skipped when this step was measured already, unless ``force`` (the policy changed
        without the step count moving: the final gradient step of off-policy algorithms).
        """
        step = int(self.num_timesteps)
        if step == self._last_step and not force:
            return self.last_report
        self._last_step = step
        self._measured_fingerprint = self._fingerprint()
        t0 = time.perf_counter()
        report: EmbeddingReport | None
        get_env = getattr(self.model, "get_env", None)
        training_env = get_env() if callable(get_env) else None
        if training_env is not None:
            from smembed.embedding.eval_env import sync_normalization

            sync_normalization(self.eval_env, training_env)
        try:
            report = evaluate(self.model, self.eval_env, self.starts, **self.eval_kwargs)
            notes = list(report.warnings)
        except ParameterError:  # a configuration error: the measurement itself is broken
            raise
        except (ValueError, np.linalg.LinAlgError) as e:  # a degenerate policy, not a bug of ours
            report, notes = None, [f"embedding failed: {e}"]
            self.n_failed += 1
        elapsed = time.perf_counter() - t0
        row = self._row(report, step, elapsed, notes)
        self.history.append(row)
        self._record(report, row, notes)
        draw = self._training_ended or (len(self.history) - 1) % self.figure_freq == 0
        if report is not None and self.log_figures and draw:
            self._figures(report, step)
        self.logger.dump(step)
        self._write_csv(row)
        self.total_time += time.perf_counter() - t0
        self.last_report = report
        if self.verbose:
            self._print(row, notes)
        return report

    def _row(
        self, report: EmbeddingReport | None, step: int, elapsed: float, notes: list[str]
    ) -> dict[str, Any]:
        row: dict[str, Any] = {"checkpoint": len(self.history), "timesteps": step}
        if report is None:
            row.update({c: None for c in CSV_COLUMNS[2:-2]})
            row["procrustes_error"] = 1.0  # nothing of the geometry was recovered
        else:
            row.update(report.measures)
            row.update(
                procrustes_error=report.procrustes_error,
                success_rate=report.success_rate,
                mean_length=report.mean_length,
                mean_score=report.mean_score,
                optimality=report.optimality,
                negative_share=report.negative_share,
                n_points=report.n_points,
            )
            for i, w in enumerate(report.weights[:N_SPECTRUM], start=1):
                row[f"weight_{i}"] = float(w)
        row["eval_time"] = elapsed
        row["warnings"] = " | ".join(notes)
        return row

    def _record(
        self, report: EmbeddingReport | None, row: dict[str, Any], notes: list[str]
    ) -> None:
        if report is not None:
            for key, value in report.to_dict().items():
                if not key.startswith("time/"):
                    self.logger.record(key, value)
        else:
            self.logger.record("embedding/procrustes_error", row["procrustes_error"])
            self.logger.record("embedding/failed", 1.0)
        self.logger.record("embedding/eval_time", row["eval_time"])
        self.logger.record("embedding/n_warnings", float(len(notes)))

    def _quality(self) -> tuple[str, list[float]]:
        for key in ("optimality", "mean_score", "success_rate"):
            values = [r.get(key) for r in self.history]
            if all(v is not None for v in values):
                return key, [float(v) for v in values if v is not None]
        return "success_rate", [float(r.get("success_rate") or 0.0) for r in self.history]

    def _figures(self, report: EmbeddingReport, step: int) -> None:
        from stable_baselines3.common.logger import Image

        from smembed.embedding.figures import (
            embedding_figure,
            error_quality_figure,
            render_rgb,
            save_figure,
            scree_figure,
        )

        name, quality = self._quality()
        figs = {
            "embedding": embedding_figure(
                report.poses,
                report.aligned_points,
                title=f"step {step}: Procrustes error {report.procrustes_error:.3f}",
            ),
            "scree": scree_figure({report.method: report.weights}, title=f"step {step}"),
            "error_vs_quality": error_quality_figure(
                [r["timesteps"] for r in self.history],
                [r["procrustes_error"] for r in self.history],
                quality,
                quality_name=name.replace("_", " "),
            ),
        }
        for key, fig in figs.items():
            rgb = render_rgb(fig)  # drawn once, for TensorBoard and the PNG files
            self.logger.record(
                f"figures/{key}", Image(rgb, "HWC"), exclude=("stdout", "log", "json", "csv")
            )
            if self.log_path is not None:
                folder = self.log_path / "figures"
                save_figure(rgb, folder / f"{key}.png")
                if key == "embedding":
                    save_figure(rgb, folder / f"embedding_{step:09d}.png")

    def _write_csv(self, row: dict[str, Any]) -> None:
        if self.csv_path is None:
            return
        columns = [*CSV_COLUMNS[:-1], *(f"weight_{i}" for i in range(1, 11)), CSV_COLUMNS[-1]]
        new = not self.csv_path.exists()
        self.csv_path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.csv_path, "a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
            if new:
                writer.writeheader()
            writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})

    def _print(self, row: dict[str, Any], notes: list[str]) -> None:
        if len(self.history) == 1:
            print(
                f"{'checkpoint':>10} {'timesteps':>10} {'error':>7} {'success':>7} "
                f"{'optimal':>7} {'score':>7} {'eval s':>6}"
            )

        def fmt(v: Any) -> str:
            return "     -" if v is None else f"{v:7.3f}"

        print(
            f"{row['checkpoint']:>10} {row['timesteps']:>10} {fmt(row['procrustes_error'])} "
            f"{fmt(row['success_rate'])} {fmt(row['optimality'])} {fmt(row['mean_score'])} "
            f"{row['eval_time']:6.2f}"
        )
        for note in notes:
            if note.startswith("embedding failed"):
                warnings.warn(note, stacklevel=2)


def _free_csv_path(folder: Path) -> Path:
    """Return ``folder/embedding.csv``, or ``embedding_<k>.csv`` if it exists (never overwrite)."""
    path = folder / "embedding.csv"
    k = 1
    while path.exists():
        path = folder / f"embedding_{k}.csv"
        k += 1
    return path
