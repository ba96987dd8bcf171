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
   (``strides=(1, 2)``), so that a run can be re-read with half the snapshots. With
   ``bridge_steps``, where a bracket's upper end lies more than ``bridge_tolerance``
   above its level, it searches the straight segment between the bracket's two snapshots in
   parameter space for a policy at the level (:mod:`embedding.bridges`, quality only) and
   narrows the bracket to the bridges around the level (:attr:`reads`); those are embedded too,
   and written as rows with ``bridge_lo``, ``bridge_hi``, ``bridge_alpha`` (no checkpoints of
   the run: the writers get them as :meth:`~embedding.writers.CheckpointWriter.write_quality`);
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

from smembed._checks import Int, Real, check
from smembed.embedding.brackets import (
    COARSE,
    STRIDES,
    Bracket,
    bracket,
    interpolate,
    read_curve,
    search,
)
from smembed.embedding.bridges import blend, blend_normalization, read_points
from smembed.embedding.callback import SensorimotorEmbeddingCallback, checkpoint_row
from smembed.embedding.pipeline import evaluate, policy_quality
from smembed.embedding.rollouts import Trajectories, rollout
from smembed.embedding.writers import Checkpoint

__all__ = [
    "BRIDGE_COLUMNS",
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
#: Snapshots kept over a run (every 1 % of the budget).
N_SNAPSHOTS = 100
#: Memory for the search's rollouts kept for the embedding (:class:`LevelReadingCallback`).
KEEP_BYTES = 256 * 2**20
#: Columns naming a bridge's row (:mod:`embedding.bridges`): its bracket's two snapshots and
#: how far from the first to the second it lies (``checkpoint`` is the first).
BRIDGE_COLUMNS = ("bridge_lo", "bridge_hi", "bridge_alpha")
#: A bridge search's defaults: rollouts per bracket (0: none), and how close above a level.
BRIDGE_STEPS, BRIDGE_TOLERANCE = 0, 0.01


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
    bridge_steps : int, default=0
        Where a bracket's upper end lies more than ``bridge_tolerance`` above its level, search
        the segment between its ends for a policy at the level (:mod:`embedding.bridges`) with
        at most this many quality rollouts, and embed the one found: the level is read there
        (:attr:`reads`). 0: no bridges (read between the bracket's ends).
    bridge_tolerance : float, default=0.01
        How far above a level a policy may be to be read as at it.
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
        bridge_steps: int = BRIDGE_STEPS,
        bridge_tolerance: float = BRIDGE_TOLERANCE,
        **kwargs: Any,
    ) -> None:
        check("n_snapshots", n_snapshots, Int(low=2))
        check("bridge_steps", bridge_steps, Int(low=0))
        check("bridge_tolerance", bridge_tolerance, Real(low=0.0, high=1.0))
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
        self.bridge_steps, self.bridge_tolerance = int(bridge_steps), float(bridge_tolerance)
        self.bridges: dict[tuple[int, int, float], float] = {}
        """Evaluated bridges, ``(lower, upper, alpha) -> quality`` (:mod:`embedding.bridges`)."""
        self.reads: dict[tuple[str, int], tuple[Any, Any]] = {}
        """``(level name, stride) ->`` the two points the level is read between: snapshot
        indices, or bridges ``(lower, upper, alpha)`` (the bracket's ends without bridges)."""
        self._kept: dict[int | tuple[int, int, float], Trajectories] = {}
        self._kept_bytes = 0
        self._every = 1
        self._last_snap = 0
        self._last_updates: Any = None

    # -- keeping snapshots ---------------------------------------------------------------------
    def _on_training_start(self) -> None:
        if self.log_path is None and self.logger is not None and self.logger.get_dir():
            self.set_log_path(self.logger.get_dir())
        self.snapshots, self.rows, self.qualities, self.brackets = [], [], {}, {}
        self.bridges, self.reads = {}, {}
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

    def _activate(self, snap: _Snapshot) -> None:
        """Load ``snap`` into the model and its normalisation into the eval env."""
        from smembed.embedding.eval_env import sync_normalization

        self._restore(snap)
        get_env = getattr(self.model, "get_env", None)
        training_env = get_env() if callable(get_env) else None
        if training_env is not None:
            sync_normalization(self.eval_env, training_env)

    def read(self) -> None:
        """Evaluate the snapshots' quality, find the brackets, embed their ends; write rows."""
        by_index: dict[int, dict[str, Any]] = {}
        n, levels = len(self.snapshots), list(self.levels.values())

        def quality_of(i: int) -> float:
            by_index[i] = self._quality_rollout(i, self.snapshots[i])
            return self._quality_value(by_index[i])

        self.qualities = search(quality_of, n, levels, self.coarse, self.strides)
        for name, level in self.levels.items():
            for stride in self.strides:
                self.brackets[(name, stride)] = bracket(self.qualities, level, stride, n - 1)
        embed = {0, n - 1}
        for b in self.brackets.values():
            embed |= {i for i in (b.lower, b.upper) if i is not None}
        try:
            bridged = self._search_bridges()
            for i in sorted(self.qualities.keys() | embed):
                if i in embed:
                    self._embed(i, by_index.get(i), final=i == n - 1)
                else:
                    self._write_quality(by_index[i])
            read_at = {point for ends in self.reads.values() for point in ends}
            for key, row in sorted(bridged.items()):
                if key in read_at:
                    self._embed(key, row, final=False)
                else:
                    self._write_quality(row)
        finally:
            self._kept.clear()
            self._kept_bytes = 0

    def _quality_rollout(self, key: int | tuple[int, int, float], snap: _Snapshot) -> dict:
        """Roll ``snap`` out from the starts; return its quality row (its rollouts kept)."""
        self._activate(snap)
        kw = self.eval_kwargs
        t0 = time.perf_counter()
        trajs = rollout(
            self.model, self.eval_env, self.starts, n_samples=kw["n_samples"],
            deterministic=kw["deterministic"], max_steps=kw["max_steps"], seed=kw["seed"],
        )  # fmt: skip
        quality = policy_quality(trajs, self.eval_env)
        row = quality_row(snap.index, snap.timesteps, quality, time.perf_counter() - t0)
        if isinstance(key, tuple):
            row.update(zip(BRIDGE_COLUMNS, key, strict=True))
        self.quality_time += row["eval_time"]
        size = _nbytes(trajs)
        if self._kept_bytes + size <= self.keep_bytes:  # for the embedding, if it is read
            self._kept[key], self._kept_bytes = trajs, self._kept_bytes + size
        return row

    def _search_bridges(self) -> dict[tuple[int, int, float], dict[str, Any]]:
        """Search each wide bracket's segment for a policy at its level (:mod:`.bridges`).

        Fills :attr:`bridges` and :attr:`reads` (:func:`embedding.bridges.read_points`);
        returns the bridges' quality rows.
        """
        rows: dict[tuple[int, int, float], dict[str, Any]] = {}

        def quality_of(lo: int, hi: int, alpha: float) -> float:
            key = (lo, hi, alpha)
            rows[key] = self._quality_rollout(key, self._bridge(lo, hi, alpha))
            return self._quality_value(rows[key])

        self.bridges, self.reads = read_points(
            self.brackets, self.qualities, self.levels, quality_of, self.bridge_steps,
            self.bridge_tolerance,
        )  # fmt: skip
        return rows

    def _bridge(self, lo: int, hi: int, alpha: float) -> _Snapshot:
        """Return the policy a fraction ``alpha`` of the way from snapshot ``lo`` to ``hi``."""
        a, b = self.snapshots[lo], self.snapshots[hi]
        step = round(a.timesteps + alpha * (b.timesteps - a.timesteps))
        norm = blend_normalization(a.normalization, b.normalization, alpha)
        return _Snapshot(lo, step, blend(a.state, b.state, alpha), norm)

    def _write_quality(self, row: dict[str, Any]) -> None:
        self.rows.append(row)
        for w in self.writers:
            w.write_quality(row)

    def _embed(
        self, key: int | tuple[int, int, float], searched: dict[str, Any] | None, final: bool
    ) -> None:
        """Measure a snapshot (``key`` its index) or a bridge (``key`` ``(lo, hi, alpha)``).

        ``searched`` is its quality row from the search, if it had one: a failed measurement
        keeps that row's quality, and a quality that differs from it is noted. A snapshot is
        handed to the writers as a checkpoint; a bridge's row only to ``write_quality`` (it is
        no checkpoint of the run: :class:`~embedding.writers.RowWriter` passes it on).
        """
        bridge = isinstance(key, tuple)
        snap = self._bridge(*key) if bridge else self.snapshots[key]
        self._activate(snap)
        t0 = time.perf_counter()
        given = self._kept.pop(key, None)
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
        row = checkpoint_row(report, snap.index, snap.timesteps, spent, notes)
        if report is None and searched is not None:  # failed: the quality is the search's
            row.update({k: searched[k] for k in QUALITY_COLUMNS})
        row["embedded"] = 1
        if bridge:
            row.update(zip(BRIDGE_COLUMNS, key, strict=True))
            self.total_time += time.perf_counter() - t0
            self._write_quality(row)
            return
        self.history.append(row)
        self.rows.append(row)
        self.last_report = report
        self.last_checkpoint = Checkpoint(row, report, notes, self.history, final, False)
        self._on_event()
        self.total_time += time.perf_counter() - t0
        if key not in self.qualities:
            self.qualities[key] = self._quality_value(row)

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
