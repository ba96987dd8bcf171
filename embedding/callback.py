"""``SensorimotorEmbeddingCallback``: the embedding at every checkpoint of any SB3-style training.

It works with anything that calls SB3 callbacks: LSPI (one call per policy iteration), every
Stable-Baselines3 and sb3-contrib algorithm (one call per environment step of the vectorised
training env), a user's own algorithm built on ``BaseAlgorithm``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EventCallback

from smembed._checks import Int, ParameterError, check
from smembed.embedding.mds import N_SPECTRUM
from smembed.embedding.pipeline import EmbeddingReport, evaluate
from smembed.embedding.settings import DEFAULTS, MeasurementSettings
from smembed.embedding.writers import (
    CSV_COLUMNS,
    Checkpoint,
    CheckpointWriter,
    CsvWriter,
    FigureWriter,
    default_writers,
    summary_line,
)

__all__ = [
    "CSV_COLUMNS",
    "N_CHECKPOINTS",
    "SensorimotorEmbeddingCallback",
    "checkpoint_every",
    "checkpoint_row",
]

#: Checkpoints over a run when ``eval_freq`` is None (besides the one at start and the final).
N_CHECKPOINTS = 10


def checkpoint_every(
    total_timesteps: int, n_envs: int = 1, n_checkpoints: int = N_CHECKPOINTS
) -> int:
    """Return the ``eval_freq`` that spreads ``n_checkpoints`` checkpoints over a budget.

    The one checkpoint schedule: the callback's default, ``smembed train``'s, the suite's and
    the reproductions' (a test fails if the formula is written anywhere else). An SB3 callback
    is called once per step of the vectorised env, that is every ``n_envs`` timesteps, so
    ``total_timesteps // (n_checkpoints * n_envs)`` calls, at least 1.

    Parameters
    ----------
    total_timesteps : int
        The training budget still to run (timesteps, all envs together).
    n_envs : int, default=1
        Envs of the vectorised training env.
    n_checkpoints : int, default=N_CHECKPOINTS
        Checkpoints over the budget, besides the one at start and the final one.

    Returns
    -------
    int
        Callback calls between checkpoints, at least 1.

    Examples
    --------
    >>> checkpoint_every(20_000, n_envs=8)
    250
    >>> checkpoint_every(100, n_envs=8, n_checkpoints=20)
    1
    """
    check("n_envs", n_envs, Int(low=1))
    check("n_checkpoints", n_checkpoints, Int(low=1))
    return max(1, int(total_timesteps) // (n_checkpoints * n_envs))


class SensorimotorEmbeddingCallback(EventCallback):
    """Run :func:`embedding.evaluate` at checkpoints and log what it finds.

    At each checkpoint (training start, every ``eval_freq`` calls, training end) it rolls the
    current policy out on ``eval_env`` from the same start poses and embeds the trajectories;
    its writers (:mod:`embedding.writers`, SB3 callbacks it calls as ``EventCallback`` calls its
    child) record, at ``num_timesteps``:

    - scalars ``embedding/procrustes_error``, ``embedding/negative_share``,
      ``embedding/weight_1..k`` (scree), ``policy/success_rate``, ``policy/mean_length``,
      ``policy/mean_score``, ``policy/optimality`` (where the env knows shortest paths),
      ``embedding/eval_time`` (seconds), ``embedding/n_warnings`` and what the error is made of
      (:data:`embedding.report.MEASURES`): ``policy/coverage``, ``embedding/error_reached``,
      ``embedding/aliased_share``, ``embedding/graded_error``;
    - figures, as TensorBoard images and as PNG files under ``<log_path>/figures/``: the
      embedding aligned on the ground truth with a segment to each true pose (the paper's Fig. 6),
      the scree plot, and Procrustes error against policy quality over all checkpoints so far;
    - one row per checkpoint in ``<log_path>/embedding.csv`` (flushed at once, so results
      survive an interrupted run and need no TensorBoard); a timestep has one row: the
      checkpoint due at the last call of training is taken after the algorithm's last update;
    - with ``verbose=1``, a console row per checkpoint with the paper's error, the graded
      error and coverage, and a summary line at the end (:meth:`summary`).

    A poor policy never stops training: what went wrong (no start reached the goal, identical
    trajectories, a degenerate distance matrix) is counted in ``embedding/n_warnings`` and
    written to the CSV's ``warnings`` column; what makes the number meaningless (identical
    trajectories, a failed measurement) is also warned about on the console
    (:class:`embedding.writers.MeaninglessMeasurementWarning`) and written to TensorBoard as
    text (``embedding/warnings``, and ``embedding/meaningless`` = 1); a measurement that raised
    ``ValueError`` or ``LinAlgError`` is such a flagged row (counted in :attr:`n_failed`). A
    broken measurement is not: a bad setting (unknown ``distance``, fewer than
    ``n_components + 1`` starts) is an error at construction, a
    :class:`smembed._checks.ParameterError` at a checkpoint is raised, and so is any other
    exception.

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
    eval_freq : int, optional
        Checkpoint every ``eval_freq`` callback calls (LSPI: policy iterations; SB3: steps of the
        vectorised env, so ``eval_freq * n_envs`` timesteps). None (the default): every call of
        a batch algorithm (``batch_learning``, as LSPI), else :data:`N_CHECKPOINTS` (10)
        checkpoints over the run, :func:`checkpoint_every` (as ``smembed train``):
        the curve a user reads, at about 5% of a 20k-step PPO run (``smembed bench
        checkpoint``). It was 1 before, a checkpoint per env step.
    starts : array-like of shape (n, d_pose), optional
        Start poses; default: :func:`embedding.protocol.draw_starts` ``(eval_env,
        n_eval_starts, seed)``, drawn once so every checkpoint uses the same starts.
    n_eval_starts : int, optional
        How many default starts (None: the env's default), at least ``n_components + 1``; up
        to 100,000 and more: above
        :data:`embedding.landmark.LANDMARK_ABOVE` (3,000) starts the measurement uses landmark
        MDS (``method="auto"``), and the warnings column says so.
    method : {"auto", "full", "landmark"}, default="auto"
        Passed to :func:`embedding.evaluate`, as are ``n_landmarks`` and ``landmark_method``.
        These and the measurement settings below (``distance`` to ``max_steps``) have
        :func:`embedding.evaluate`'s defaults and checks, from one place
        (:class:`embedding.settings.MeasurementSettings`), checked at construction.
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
        the end of training.
    background_figures : bool, default=True
        Draw in a second process (:mod:`embedding.figure_worker`): training does not wait for
        the drawing, and every figure is written before training end returns (also after a
        Ctrl-C that stops training). False: draw in line.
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
        1 prints a row per checkpoint and the summary line.
    writers : list of CheckpointWriter, optional
        The outputs (:mod:`embedding.writers`); default: CSV, TensorBoard, the figures (with
        ``log_figures``) and the console, with the settings above. Given writers are used as
        they are (``log_path`` no longer sets their paths).
    """

    def __init__(
        self,
        eval_env: Any = None,
        eval_freq: int | None = None,
        *,
        eval_env_kwargs: dict[str, Any] | None = None,
        starts: npt.ArrayLike | None = None,
        n_eval_starts: int | None = None,
        distance: Any = DEFAULTS.distance,
        n_components: int = DEFAULTS.n_components,
        n_samples: int = DEFAULTS.n_samples,
        aggregate: str = DEFAULTS.aggregate,
        deterministic: bool = DEFAULTS.deterministic,
        max_steps: int | None = DEFAULTS.max_steps,
        method: str = DEFAULTS.method,
        n_landmarks: int | None = DEFAULTS.n_landmarks,
        landmark_method: str = DEFAULTS.landmark_method,
        log_path: str | Path | None = None,
        log_figures: bool = True,
        figure_freq: int = 5,
        background_figures: bool = True,
        eval_at_start: bool = True,
        seed: int | None = None,
        verbose: int = 0,
        hparams: dict[str, Any] | None = None,
        writers: list[CheckpointWriter] | None = None,
    ) -> None:
        check("eval_freq", eval_freq, Int(low=1, none=True))
        check("figure_freq", figure_freq, Int(low=1))
        self.measurement = MeasurementSettings(
            distance=distance, n_components=n_components, n_samples=n_samples,
            aggregate=aggregate, deterministic=deterministic, max_steps=max_steps,
            method=method, n_landmarks=n_landmarks, landmark_method=landmark_method,
        )  # fmt: skip
        """The measurement's settings, checked (:class:`embedding.settings.MeasurementSettings`)."""
        self.eval_kwargs = {**self.measurement.kwargs(), "seed": seed}
        """The keyword arguments of every checkpoint's :func:`embedding.evaluate`."""
        if starts is None:
            check("n_eval_starts", n_eval_starts, Int(low=n_components + 1, none=True))
        self.given_env = self.eval_env = _given_env(eval_env, eval_env_kwargs)
        """The env as given (or rebuilt from the training env); ``eval_env`` is it wrapped as
        the training env is, once :meth:`setup` has seen the model."""
        self._setup_for: int | None = None
        self.eval_freq, self._eval_freq_given = eval_freq, eval_freq is not None
        self._starts_arg, self._n_eval_starts = starts, n_eval_starts
        self._seed, self._n_components = seed, n_components
        self.starts = np.zeros((0, 0))
        if self.given_env is not None:
            self._draw_starts()
        self.log_figures, self.figure_freq = log_figures, int(figure_freq)
        self.eval_at_start, self.hparams = eval_at_start, hparams
        self._reset_record()
        self._custom_writers = writers is not None
        self.writers = list(writers) if writers is not None else default_writers(
            None, None, log_figures=log_figures, figure_freq=figure_freq,
            background=background_figures, verbose=verbose, config=self.run_config,
        )  # fmt: skip
        super().__init__(CallbackList(list[BaseCallback](self.writers)), verbose=verbose)
        for w in self.writers:
            w.source = self
        self.log_path: Path | None
        self.csv_path: Path | None
        self.set_log_path(log_path)

    def _reset_record(self) -> None:
        """Start with no checkpoint: the history, the last report, the counters."""
        self.history: list[dict[str, Any]] = []
        self.last_report: EmbeddingReport | None = None
        self.last_checkpoint: Checkpoint | None = None
        self.total_time = 0.0
        self.n_failed = 0
        """Checkpoints whose measurement failed (a flagged row with no report)."""
        self._last_step: int | None = None
        self._measured_fingerprint: str | None = None

    def _draw_starts(self) -> None:
        from smembed.embedding.protocol import draw_starts

        starts, name, k = self._starts_arg, "starts", self._n_components
        if starts is None:
            name = "n_eval_starts"
            try:
                starts = draw_starts(self.given_env, self._n_eval_starts, self._seed)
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
        if self._custom_writers:
            return
        for w in self.writers:
            if isinstance(w, CsvWriter):
                w.path = self.csv_path
            elif isinstance(w, FigureWriter):
                w.folder = None if self.log_path is None else self.log_path / "figures"

    # -- SB3 hooks -----------------------------------------------------------------------------
    def init_callback(self, model: Any) -> None:
        """Check the evaluation env against ``model`` (:meth:`setup`), then initialise."""
        self.setup(model)
        super().init_callback(model)

    def _on_training_start(self) -> None:
        if self.log_path is None and self.logger is not None and self.logger.get_dir():
            self.set_log_path(self.logger.get_dir())
        self._resolve_eval_freq()
        super()._on_training_start()  # the writers' (TensorBoard's config)
        if self.eval_at_start:
            self.checkpoint()

    def _resolve_eval_freq(self) -> None:
        """``eval_freq=None``: every call of a batch algorithm, else :data:`N_CHECKPOINTS`."""
        if self._eval_freq_given:
            return
        model = self.model
        if getattr(model, "batch_learning", False):
            self.eval_freq = 1
            return
        n_envs = int(getattr(model, "n_envs", 1) or 1)
        left = int(getattr(model, "_total_timesteps", 0)) - int(self.num_timesteps)
        self.eval_freq = checkpoint_every(left, n_envs)

    def _on_step(self) -> bool:
        if self.n_calls % (self.eval_freq or 1) == 0:
            if self._training_ends_now():
                return True  # measured once, at training end, after the last update
            self.checkpoint()
        return True

    def _training_ends_now(self) -> bool:
        """Whether this call is the last of training (its checkpoint is taken at the end)."""
        total = getattr(self.model, "_total_timesteps", None)
        return isinstance(total, (int, np.integer)) and bool(self.num_timesteps >= total)

    def _on_training_end(self) -> None:
        self._measure_final()
        if self.callback is not None:
            self.callback.on_training_end()  # the writers finish: figures written, hparams

    def _measure_final(self) -> None:
        # The final policy is always measured, once. SB3 algorithms update after the last
        # callback call of a rollout (PPO's epochs, DQN's gradient steps), so the checkpoint due
        # at the last call is taken here; a step measured before its policy changed is
        # measured again and its row replaced (one row per timestep).
        step = int(self.num_timesteps)
        if self._last_step != step:
            self.checkpoint(final=True)
        elif self._fingerprint() != self._measured_fingerprint:
            self.checkpoint(force=True, final=True)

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
    def checkpoint(self, force: bool = False, final: bool = False) -> EmbeddingReport | None:
        """Measure the current policy now and hand it to the writers.

        Skipped when this step was measured already, unless ``force`` (the policy changed
        without the step count moving): then the new measurement replaces that step's row.
        """
        step = int(self.num_timesteps)
        if step == self._last_step and not force:
            return self.last_report
        replaces = step == self._last_step and bool(self.history)
        self._last_step = step
        self._measured_fingerprint = self._fingerprint()
        t0 = time.perf_counter()
        report, notes = self._measure()
        if replaces:
            self.history.pop()
        row = checkpoint_row(report, len(self.history), step, time.perf_counter() - t0, notes)
        self.history.append(row)
        self.last_report = report
        self.last_checkpoint = Checkpoint(row, report, notes, self.history, final, replaces)
        self._on_event()  # the writers
        self.total_time += time.perf_counter() - t0
        return report

    def _measure(self) -> tuple[EmbeddingReport | None, list[str]]:
        from smembed.embedding.eval_env import sync_normalization

        get_env = getattr(self.model, "get_env", None)
        training_env = get_env() if callable(get_env) else None
        if training_env is not None:
            sync_normalization(self.eval_env, training_env)
        try:
            report = evaluate(self.model, self.eval_env, self.starts, **self.eval_kwargs)
        except ParameterError:  # a configuration error: the measurement itself is broken
            raise
        except (ValueError, np.linalg.LinAlgError) as e:  # a degenerate policy, not a bug of ours
            self.n_failed += 1
            return None, [f"embedding failed: {e}"]
        return report, list(report.warnings)

    def summary(self) -> str:
        """One line: the first and the last checkpoint's errors, coverage beside each."""
        return summary_line(self.history) if self.history else "embedding: no checkpoint"


def _given_env(eval_env: Any, eval_env_kwargs: dict[str, Any] | None) -> Any:
    """Return the evaluation env of ``eval_env`` (an env, an id made with the kwargs, or None)."""
    from smembed.embedding.protocol import check_sensorimotor_env

    if isinstance(eval_env, str):
        import gymnasium as gym

        eval_env = gym.make(eval_env, **(eval_env_kwargs or {}))
    elif eval_env_kwargs:
        raise ValueError("eval_env_kwargs only applies when eval_env is an env id.")
    if eval_env is not None:
        check_sensorimotor_env(eval_env)
    return eval_env


def checkpoint_row(
    report: EmbeddingReport | None, index: int, step: int, elapsed: float, notes: list[str]
) -> dict[str, Any]:
    """Return the CSV row of one checkpoint (:data:`CSV_COLUMNS` and the scree weights)."""
    row: dict[str, Any] = {"checkpoint": index, "timesteps": step}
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


def _free_csv_path(folder: Path) -> Path:
    """Return ``folder/embedding.csv``, or ``embedding_<k>.csv`` if it exists (never overwrite)."""
    path = folder / "embedding.csv"
    k = 1
    while path.exists():
        path = folder / f"embedding_{k}.csv"
        k += 1
    return path
