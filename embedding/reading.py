"""Read a training run at quality levels, not at checkpoints.

A run measured at evenly spaced checkpoints is read at whatever quality a checkpoint happens to
land on, and where geometry rises steeply with quality that landing point decides the reading
(issue 28). :class:`LevelReadingCallback` reads a run at declared *quality levels* instead:

1. while the learner trains it keeps **policy snapshots**, a copy of the policy's parameters
   every ``1 / n_snapshots`` of the budget, kept only when the parameters changed (a PPO policy
   changes once per rollout, a DQN one every few steps; LSPI once per iteration: every
   iteration is a snapshot). A snapshot is taken at a rollout's start (SB3 updates after a
   rollout, so the timesteps are those the policy was trained on) or step. Snapshot 0 is the
   untrained policy, the last one the final policy;
2. at training end it evaluates only the **quality** (rollouts from the starts, no embedding)
   on every ``coarse``-th snapshot and the last, then, for each level, bisects the first coarse
   interval whose right end reaches the level down to adjacent snapshots (:func:`search`): the
   level's **bracket** is the last snapshot below the level and the first at or above it
   (:func:`bracket`). It does so on the full snapshot grid and on every other snapshot
   (``strides=(1, 2)``), so that a run can be re-read with half the snapshots;
3. it runs the **embedding** only on the bracket ends, the untrained and the final policy, and
   writes every evaluated snapshot as a row (``embedded`` 1 for the embedded ones, 0 for the
   quality-only rows). A snapshot the search evaluated is embedded from the search's own
   rollouts (the same starts, seed and settings: the same trajectories), not rolled out again,
   while they fit in ``keep_bytes``; its row's ``eval_time`` is the rollout's and the
   embedding's together, as when it is rolled out again.

A run's geometry at a level is then read at exactly the level, in quality, from its embedded
snapshots: a monotone cubic through them (:func:`read_curve`), which between the bracket's two
ends follows the curve's bend (a straight line between the ends, :func:`interpolate`, reads a
learner that jumps past a level in large updates higher on a convex curve). A learner whose
quality jumps past a level in one update (PPO's rollout, LSPI's iteration) has no policy at the
level; the bracket's width says how far the estimate reaches. A run that never reaches a level
is censored there; one whose first snapshot is already at the level is read there.

Limits, by construction: the first crossing is the first *seen* on the coarse grid and then
refined: a run whose quality rises above a level and falls back between two coarse snapshots is
not seen to cross there (the coarse grid is 11 points of the budget by default); and within a
coarse interval the bisection finds a crossing between adjacent snapshots, the first one when
quality rises monotonically there.

Bisection, not a scan of every snapshot: quality-only rollouts cost what the embedding's
rollouts cost (``smembed bench checkpoint``; on PointMaze a rollout of 35 starts takes about a
second), so evaluating 100 snapshots would cost more than the 12 embeddings it replaces.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import EventCallback

from smembed._checks import Int, check
from smembed.embedding.callback import SensorimotorEmbeddingCallback, checkpoint_row
from smembed.embedding.pipeline import evaluate, policy_quality
from smembed.embedding.rollouts import Trajectories, rollout
from smembed.embedding.writers import Checkpoint

__all__ = [
    "QUALITY_COLUMNS",
    "Bracket",
    "LevelReadingCallback",
    "bracket",
    "interpolate",
    "quality_row",
    "read_curve",
    "search",
]

#: Columns of a quality-only row (besides ``checkpoint``, ``timesteps``, ``embedded``).
QUALITY_COLUMNS = ("success_rate", "mean_length", "mean_score", "optimality")
#: Snapshots kept over a run (every 1 % of the budget) and the coarse grid's step.
N_SNAPSHOTS, COARSE = 100, 10
STRIDES = (1, 2)
#: Memory for the search's rollouts kept for the embedding (:class:`LevelReadingCallback`).
KEEP_BYTES = 256 * 2**20


# -- the search, on qualities alone --------------------------------------------------------------
@dataclass(frozen=True)
class Bracket:
    """Where a run first reaches a quality level, on one snapshot grid.

    ``upper`` is the first evaluated snapshot on the grid whose quality is at or above
    ``level`` (None: the run never reached it, censored); ``lower`` the evaluated grid snapshot
    before it (None when ``upper`` is the grid's first).
    """

    level: float
    stride: int
    lower: int | None
    upper: int | None

    @property
    def censored(self) -> bool:
        """Whether the run never reached the level."""
        return self.upper is None


def _on_grid(index: int, stride: int, last: int) -> bool:
    return index % stride == 0 or index == last


def _reached(q: float, level: float) -> bool:
    return math.isfinite(q) and q >= level


def bracket(
    qualities: Mapping[int, float], level: float, stride: int = 1, last: int | None = None
) -> Bracket:
    """Return the first evaluated snapshot at or above ``level`` and the one before it.

    Parameters
    ----------
    qualities : mapping of snapshot index -> quality
        The evaluated snapshots (NaN: the evaluation failed, below every level).
    level : float
    stride : int, default=1
        Read on every ``stride``-th snapshot (and the last): 2 re-reads with half of them.
    last : int, optional
        The run's last snapshot (default: the highest evaluated index); always on the grid.
    """
    top = max(qualities) if last is None else last
    grid = sorted(i for i in qualities if _on_grid(i, stride, top))
    for k, i in enumerate(grid):
        if _reached(qualities[i], level):
            return Bracket(level, stride, grid[k - 1] if k else None, i)
    return Bracket(level, stride, grid[-1] if grid else None, None)


def search(
    quality_of: Callable[[int], float],
    n: int,
    levels: Sequence[float],
    coarse: int = COARSE,
    strides: Sequence[int] = STRIDES,
) -> dict[int, float]:
    """Evaluate just enough snapshots that every level's bracket joins adjacent snapshots.

    Quality is evaluated on every ``coarse``-th snapshot and the last; then, for each level
    and stride, the bracket of the snapshots evaluated so far (:func:`bracket`) is bisected on
    that stride's grid until no unevaluated grid snapshot lies between its ends. Repeated until
    no bracket changes, so that :func:`bracket` of the returned qualities gives the same
    brackets to whoever reads them again (the suite's report).

    Parameters
    ----------
    quality_of : callable
        Snapshot index -> quality (each index is asked once).
    n : int
        Number of snapshots (indices ``0 .. n - 1``).
    levels : sequence of float
    coarse : int, default=10
    strides : sequence of int, default=(1, 2)

    Returns
    -------
    dict
        Evaluated snapshot index -> quality.
    """
    check("n", n, Int(low=1))
    check("coarse", coarse, Int(low=1))
    last = n - 1
    q: dict[int, float] = {}

    def ask(i: int) -> float:
        if i not in q:
            q[i] = float(quality_of(i))
        return q[i]

    for i in sorted({*range(0, n, coarse), last}):
        ask(i)
    changed = True
    while changed:
        changed = False
        for level in sorted(levels):
            for stride in sorted(strides, reverse=True):
                b = bracket(q, level, stride, last)
                if b.upper is None:
                    continue
                low = -1 if b.lower is None else b.lower
                gap = [i for i in range(low + 1, b.upper) if _on_grid(i, stride, last)]
                if not gap:
                    continue
                lo, hi = -1, len(gap)  # gap[lo] < level (or the lower end), gap[hi] >= level
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    if _reached(ask(gap[mid]), level):
                        hi = mid
                    else:
                        lo = mid
                changed = True
    return q


def interpolate(level: float, q_lo: float, g_lo: float, q_hi: float, g_hi: float) -> float:
    """Geometry at exactly ``level``, linear in quality between a bracket's two ends.

    ``q_hi >= level > q_lo``; where ``q_hi == level`` (or the ends share a quality) it is
    ``g_hi``. NaN when a needed end is NaN.
    """
    if q_hi == level or not q_hi > q_lo:
        return g_hi
    t = (level - q_lo) / (q_hi - q_lo)
    return g_lo + t * (g_hi - g_lo)


def read_curve(
    level: float,
    qualities: Sequence[float],
    geometries: Sequence[float],
    ends: tuple[float, float, float, float],
) -> float:
    """Geometry at exactly ``level`` from a run's embedded snapshots, by a monotone cubic.

    The run's embedded snapshots give points (quality, geometry); scipy's
    ``PchipInterpolator`` through them (sorted by quality, points at one quality averaged) is
    evaluated at ``level``. Between a bracket's two ends it follows the curve's bend (the slopes
    at the ends come from the neighbouring points), where a straight line between the ends
    (:func:`interpolate`) overestimates a convex curve and underestimates a concave one by an
    amount that grows with the bracket: a learner that jumps past a level in large updates
    would be read higher than one that creeps up to it. With fewer than three distinct
    qualities, or a level outside the bracket, it is :func:`interpolate` of ``ends``
    (``q_lo, g_lo, q_hi, g_hi``).
    """
    from scipy.interpolate import PchipInterpolator

    q_lo, g_lo, q_hi, g_hi = ends
    line = interpolate(level, q_lo, g_lo, q_hi, g_hi)
    q = np.asarray(qualities, dtype=float)
    g = np.asarray(geometries, dtype=float)
    ok = np.isfinite(q) & np.isfinite(g)
    xs, inverse = np.unique(q[ok], return_inverse=True)
    if xs.size < 3 or not (q_lo < level <= q_hi) or not math.isfinite(line):
        return line
    ys = np.bincount(inverse, weights=g[ok]) / np.bincount(inverse)
    return float(PchipInterpolator(xs, ys)(level))


def quality_row(
    index: int,
    step: int,
    quality: tuple[float, float, float, float | None, list[str]],
    elapsed: float,
) -> dict[str, Any]:
    """Return the row of a quality-only evaluation (:func:`embedding.pipeline.policy_quality`)."""
    success, length, score, optimality, notes = quality
    return {
        "checkpoint": index,
        "timesteps": step,
        "success_rate": success,
        "mean_length": length,
        "mean_score": score,
        "optimality": optimality,
        "eval_time": elapsed,
        "warnings": " | ".join(notes),
        "embedded": 0,
    }


# -- the callback --------------------------------------------------------------------------------
@dataclass
class _Snapshot:
    index: int
    timesteps: int
    state: dict[str, Any]
    normalization: Any = None


class LevelReadingCallback(SensorimotorEmbeddingCallback):
    """The embedding read where the run's quality first reaches each level (module docstring).

    It keeps policy snapshots while training and measures them at training end: quality on
    the snapshots :func:`search` asks for, the embedding on the untrained policy, the final one
    and every level's bracket ends (on both strides). Its writers get the embedded snapshots as
    checkpoints (``history``), in snapshot order, and every evaluated snapshot's row is in
    :attr:`rows` (``embedded`` 0 or 1): what the geometry suite reads.

    Parameters
    ----------
    eval_env : gymnasium.Env or str, optional
        As :class:`~embedding.callback.SensorimotorEmbeddingCallback`'s.
    levels : mapping of str to float
        The quality levels (``{"below": 0.8, "competence": 0.9, "full": 1.0}``).
    quality : str or callable, default="success_rate"
        The quality a level is on: a column of a quality row (``optimality``, ``success_rate``,
        ``mean_score``) or a function of the row (the suite's normalised score).
    n_snapshots : int, default=100
        Snapshots over the run (one every ``total_timesteps // n_snapshots`` timesteps; a batch
        learner: one per iteration).
    coarse : int, default=10
        The quality is first evaluated on every ``coarse``-th snapshot.
    strides : sequence of int, default=(1, 2)
        Snapshot grids on which the brackets are found (2: every other snapshot).
    keep_bytes : int, default=256 MiB
        Memory for the search's rollouts, kept until the embedding: beyond it a snapshot's
        rollouts are not kept, and it is rolled out again if it is embedded.
    **kwargs
        Passed to :class:`~embedding.callback.SensorimotorEmbeddingCallback` (``starts``,
        ``n_eval_starts``, ``seed``, ``distance``, ``writers``, ...; ``eval_freq`` and
        ``eval_at_start`` do not apply: the schedule is the snapshots').
    """

    def __init__(
        self,
        eval_env: Any = None,
        *,
        levels: Mapping[str, float],
        quality: str | Callable[[dict[str, Any]], float] = "success_rate",
        n_snapshots: int = N_SNAPSHOTS,
        coarse: int = COARSE,
        strides: Sequence[int] = STRIDES,
        keep_bytes: int = KEEP_BYTES,
        **kwargs: Any,
    ) -> None:
        check("n_snapshots", n_snapshots, Int(low=2))
        check("coarse", coarse, Int(low=1))
        check("keep_bytes", keep_bytes, Int(low=0))
        if not levels or not all(
            isinstance(v, (int, float)) and math.isfinite(v) for v in levels.values()
        ):
            raise ValueError(f"levels must map names to finite numbers; got {dict(levels)!r}.")
        kwargs.pop("eval_freq", None)
        super().__init__(eval_env, None, eval_at_start=False, **kwargs)
        self.levels = dict(levels)
        self.quality = quality
        self.n_snapshots, self.coarse, self.strides = int(n_snapshots), int(coarse), tuple(strides)
        self.snapshots: list[_Snapshot] = []
        self.rows: list[dict[str, Any]] = []
        """Every evaluated snapshot's row, in snapshot order (``embedded`` 0 or 1)."""
        self.qualities: dict[int, float] = {}
        self.brackets: dict[tuple[str, int], Bracket] = {}
        self.quality_time = 0.0
        """Seconds spent on quality-only rollouts (``total_time`` counts the embeddings)."""
        self.keep_bytes = int(keep_bytes)
        self._kept: dict[int, Trajectories] = {}
        self._every = 1
        self._last_snap = 0
        self._last_updates: Any = None

    # -- keeping snapshots ---------------------------------------------------------------------
    def _on_training_start(self) -> None:
        if self.log_path is None and self.logger is not None and self.logger.get_dir():
            self.set_log_path(self.logger.get_dir())
        self.snapshots, self.rows, self.qualities, self.brackets = [], [], {}, {}
        if getattr(self.model, "batch_learning", False):
            self._every = 1
        else:
            total = int(getattr(self.model, "_total_timesteps", 0)) - int(self.num_timesteps)
            self._every = max(1, total // self.n_snapshots)
        self._last_snap, self._last_updates = int(self.num_timesteps), None
        EventCallback._on_training_start(self)  # the writers' (not the parent's checkpoint)
        self._snapshot()

    def _on_rollout_start(self) -> None:
        # SB3 algorithms update after a rollout: at the next rollout's start the policy is the
        # one the updates made, at the timesteps it was trained on
        self._on_step()

    def _on_step(self) -> bool:
        if self.num_timesteps - self._last_snap >= self._every:
            self._snapshot()
        return True

    def _snapshot(self) -> None:
        """Keep the policy if it changed since the last snapshot.

        SB3 algorithms count their updates (``_n_updates``): while it stands still the policy
        did not change and nothing is copied; otherwise the parameters are compared.
        """
        updates = getattr(self.model, "_n_updates", None)
        if self.snapshots and updates is not None and updates == self._last_updates:
            return
        self._last_updates = updates
        state = {k: v.detach().clone() for k, v in self.model.policy.state_dict().items()}
        if self.snapshots and _same(self.snapshots[-1].state, state):
            return
        vec = _vec_normalize(self.model)
        norm = None
        if vec is not None:
            import copy

            norm = copy.deepcopy((vec.obs_rms, vec.ret_rms))
        step = int(self.num_timesteps)
        self.snapshots.append(_Snapshot(len(self.snapshots), step, state, norm))
        self._last_snap = step

    def _restore(self, snap: _Snapshot) -> None:
        self.model.policy.load_state_dict(snap.state)
        vec = _vec_normalize(self.model)
        if vec is not None and snap.normalization is not None:
            import copy

            vec.obs_rms, vec.ret_rms = copy.deepcopy(snap.normalization)

    # -- reading at training end ---------------------------------------------------------------
    def _on_training_end(self) -> None:
        self._snapshot()  # the final policy (kept only if it changed since the last snapshot)
        final = self.snapshots[-1]
        self.read()
        self._restore(final)
        if self.callback is not None:
            self.callback.on_training_end()

    def _quality_value(self, row: dict[str, Any]) -> float:
        if callable(self.quality):
            return float(self.quality(row))
        v = row.get(self.quality)
        return math.nan if v is None else float(v)

    def _activate(self, index: int) -> _Snapshot:
        """Load snapshot ``index`` into the model and its normalisation into the eval env."""
        from smembed.embedding.eval_env import sync_normalization

        snap = self.snapshots[index]
        self._restore(snap)
        get_env = getattr(self.model, "get_env", None)
        training_env = get_env() if callable(get_env) else None
        if training_env is not None:
            sync_normalization(self.eval_env, training_env)
        return snap

    def read(self) -> None:
        """Evaluate the snapshots' quality, find the brackets, embed their ends; write rows."""
        by_index: dict[int, dict[str, Any]] = {}
        kw = self.eval_kwargs

        kept = 0

        def quality_of(i: int) -> float:
            nonlocal kept
            snap = self._activate(i)
            t0 = time.perf_counter()
            trajs = rollout(
                self.model, self.eval_env, self.starts, n_samples=kw["n_samples"],
                deterministic=kw["deterministic"], max_steps=kw["max_steps"], seed=kw["seed"],
            )  # fmt: skip
            quality = policy_quality(trajs, self.eval_env)
            by_index[i] = quality_row(i, snap.timesteps, quality, time.perf_counter() - t0)
            self.quality_time += by_index[i]["eval_time"]
            size = _nbytes(trajs)
            if kept + size <= self.keep_bytes:  # for the embedding, if it is a bracket's end
                self._kept[i], kept = trajs, kept + size
            return self._quality_value(by_index[i])

        n, levels = len(self.snapshots), list(self.levels.values())
        self.qualities = search(quality_of, n, levels, self.coarse, self.strides)
        for name, level in self.levels.items():
            for stride in self.strides:
                self.brackets[(name, stride)] = bracket(self.qualities, level, stride, n - 1)
        embed = {0, n - 1}
        for b in self.brackets.values():
            embed |= {i for i in (b.lower, b.upper) if i is not None}
        try:
            for i in sorted(self.qualities.keys() | embed):
                if i in embed:
                    self._embed(i, by_index.get(i), final=i == n - 1)
                else:
                    self.rows.append(by_index[i])
                    for w in self.writers:
                        w.write_quality(by_index[i])
        finally:
            self._kept.clear()

    def _embed(self, index: int, searched: dict[str, Any] | None, final: bool) -> None:
        """Measure snapshot ``index`` as a checkpoint and hand it to the writers.

        ``searched`` is its quality row from the search, if it had one: a failed measurement
        keeps that row's quality, and a quality that differs from it is noted.
        """
        snap = self._activate(index)
        t0 = time.perf_counter()
        given = self._kept.pop(index, None)
        report, notes = self._measure_now(given)
        if report is not None and searched is not None:
            measured = {k: getattr(report, k) for k in QUALITY_COLUMNS}
            now, then = self._quality_value(measured), self._quality_value(searched)
            if not (math.isclose(now, then) or (math.isnan(now) and math.isnan(then))):
                notes.append(
                    f"quality {now:.6g} differs from the search's {then:.6g} on the same "
                    "snapshot (a non-deterministic rollout)"
                )
        spent = time.perf_counter() - t0
        if given is not None and searched is not None:  # its rollout was the search's
            spent += searched["eval_time"]
        row = checkpoint_row(report, index, snap.timesteps, spent, notes)
        if report is None and searched is not None:  # failed: the quality is the search's
            row.update({k: searched[k] for k in QUALITY_COLUMNS})
        row["embedded"] = 1
        self.history.append(row)
        self.rows.append(row)
        self.last_report = report
        self.last_checkpoint = Checkpoint(row, report, notes, self.history, final, False)
        self._on_event()
        self.total_time += time.perf_counter() - t0
        if index not in self.qualities:
            self.qualities[index] = self._quality_value(row)

    def _measure_now(self, given: Trajectories | None = None) -> tuple[Any, list[str]]:
        from smembed._checks import ParameterError

        try:
            report = evaluate(
                self.model, self.eval_env, self.starts, trajectories=given, **self.eval_kwargs
            )
        except ParameterError:
            raise
        except (ValueError, np.linalg.LinAlgError) as e:
            self.n_failed += 1
            return None, [f"embedding failed: {e}"]
        return report, list(report.warnings)


def _nbytes(trajs: Trajectories) -> int:
    """Return the bytes of a rollout's arrays (its per-step lists and per-start tables)."""
    steps = sum(a.nbytes for kind in (trajs.actions, trajs.motor, trajs.poses)
                for per_start in kind for a in per_start)  # fmt: skip
    tables = (trajs.starts, trajs.returns, trajs.scores, trajs.lengths, trajs.reached)
    return int(steps + sum(t.nbytes for t in tables))


def _same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    import torch

    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def _vec_normalize(model: Any) -> Any:
    from stable_baselines3.common.vec_env import unwrap_vec_normalize

    get_env = getattr(model, "get_env", None)
    env = get_env() if callable(get_env) else None
    return None if env is None else unwrap_vec_normalize(env)
