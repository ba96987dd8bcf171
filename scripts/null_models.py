"""Null models and a measure that credits knowledge (issue 33): ``results/null-models/``.

What ``results/null-models/DECLARED.md`` declared before any result, measured: on the PointMaze
UMaze and Medium, per seed and on one set of starts (``evaluation_starts(n,
rng=default_rng(seed))``, the callback's and the suite's draw), every policy is measured through
the suite's own measurement (:class:`embedding.callback.SensorimotorEmbeddingCallback`,
``log_figures=False``):

- the references: the waypoint oracle (:class:`agents.scripted.WaypointOraclePolicy`, which
  reads the true state), the random walk (:class:`embedding.rollouts.RandomPolicy`) and the
  optimal-policy band (the suite's :data:`BAND` jittered oracles, ``benchmarks.suite.trial``);
- the null models: each learner's freshly built model (``smembed train``'s
  :func:`benchmarks.train.prepare` with the learner's hyperparameter entry and the seed, no
  update: its checkpoint 0) and :data:`Config.echo_draws` pose echoes
  (:class:`embedding.nulls.PoseEchoPolicy`, draw ``d`` of seed ``s`` seeded ``1000 s + d``);
- the learners, trained by ``prepare`` with their entries, measured at ``n_checkpoints``
  evenly spaced checkpoints besides the start and the end (the suite's schedule).

From the same rollouts, every candidate of DECLARED.md (:data:`CANDIDATES`): M0 the paper's
error and M1 the graded error against the true positions, M2 and M3 the same embeddings
against the geodesic layout (:func:`benchmarks.reproduce.beyond_maze.geodesic_reference`),
M4 and M5 the reach-completed errors ``c E_reached + (1 - c)``. The DTW and graded distance
matrices are what is cached (``<out>/cache/``, git-ignored), so ``--analyse-only`` redoes every
number without a rollout; a learner's run is cached whole, under its algorithm, budget and
checkpoint count.

The same references and nulls are measured (M0, M1 only: there is no geodesic layout) on the
suite's grid and eye experiments (:data:`OTHERS`, suite v2's definitions, one seed), to flag
where a null model is at or above the oracle on the suite's measure.

Run: ``python scripts/null_models.py`` (all of it; what is cached is not measured again);
``--mazes``, ``--seeds``, ``--no-others`` measure a part; ``--analyse-only`` writes the CSVs and
the README from the cache.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

ROOT = Path(__file__).resolve().parent.parent
#: ``--mazes`` names: the recipe id and the number of starts per seed (UMaze: the suite's 35).
MAZES = {
    "umaze": ("SensorimotorPointMaze-UMaze-v3", 35),
    "medium": ("SensorimotorPointMaze-Medium-v3", 50),
}
#: The suite's other experiments checked for the flag (suite v2's definitions, one seed).
SUITE_FILE = ROOT / "benchmarks" / "suite" / "geometry-v2.yml"
OTHERS = ("grid/open", "eye/china-16", "eye/china-continuous", "eye/ballistic")
#: Draws of the optimal-policy band (the suite's ``band: {policies: 20}``).
BAND = 20
COMPETENCE = 0.9
#: Criterion 2: Spearman's rho of success and error over the failing phase, at most this.
RHO_MAX = -0.3
N_COMPONENTS = 2
CANDIDATES = {
    "M0": "paper's error vs true positions",
    "M1": "graded error vs true positions",
    "M2": "paper's error vs geodesic layout",
    "M3": "graded error vs geodesic layout",
    "M4": "reach-completed paper's error vs true positions",
    "M5": "reach-completed paper's error vs geodesic layout",
}
#: DECLARED.md: among candidates that pass, the first of these wins.
WINNER_ORDER = ("M2", "M3", "M4", "M5")
BY_CONSTRUCTION = ("M4", "M5")
NULL_KINDS = ("untrained", "echo")
#: PPO's Medium entry (100k) ended at coverage 0.82 in issue 33's run; with 300k, seed 0 first
#: reached success 1.0 at 120k (chosen on success alone). SAC keeps its entry's 100k.
MEDIUM_PPO = {"medium:ppo": 300_000}


@dataclass
class Config:
    """What the study measures and where it writes."""

    mazes: tuple[str, ...] = ("umaze", "medium")
    """Keys of :data:`MAZES`."""
    seeds: tuple[int, ...] = (0, 1, 2)
    learners: dict[str, tuple[str, ...]] = field(
        default_factory=lambda: {"umaze": ("sac", "ppo", "td3", "a2c"), "medium": ("sac", "ppo")}
    )
    """Per maze, the learners trained with checkpoints."""
    untrained: tuple[str, ...] = ("ppo", "a2c", "sac", "td3")
    """The learners whose freshly built model is a null model on the mazes."""
    budgets: dict[str, int] = field(default_factory=lambda: dict(MEDIUM_PPO))
    """``maze:algo`` -> timesteps, instead of the hyperparameter entry's ``n_timesteps``."""
    echo_draws: int = 3
    n_checkpoints: int = 10
    band: int = BAND
    others: bool = True
    """Also measure the references and nulls on :data:`OTHERS` (seed 0)."""
    out: str = "results/null-models"
    measure: bool = True
    """False: write the tables from the cache only (``--analyse-only``)."""


# -- measuring ----------------------------------------------------------------------------------
def _quiet() -> None:
    """One thread for torch and numba: the machine is shared (as the suite's trials do)."""
    import numba
    import torch

    torch.set_num_threads(1)
    numba.set_num_threads(1)


def record_of(report: Any) -> dict[str, Any]:
    """Return what the analysis needs of one measurement: both distance matrices, the reach.

    ``dtw`` is the report's own matrix (the paper's); ``graded`` is the graded distance of the
    same trajectories, computed as :func:`embedding.evaluate` computes its ``graded_error``.
    """
    from smembed.embedding.distances import GRADED, trajectory_distances

    used = report.trajectories.best()
    reached = np.asarray(used.reached.all(axis=1), dtype=bool)
    graded = trajectory_distances(used.sequences(0), GRADED, reached=reached)
    return {
        "starts": np.asarray(report.poses, dtype=float),
        "dtw": np.asarray(report.distances, dtype=float),
        "graded": np.asarray(graded, dtype=float),
        "reached": reached,
        "success_rate": float(report.success_rate),
        "mean_length": float(report.mean_length),
        "procrustes_error": float(report.procrustes_error),
        "graded_error": float(report.graded_error),
    }


def _save(path: Path, record: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.npz")
    np.savez_compressed(tmp, **record)
    tmp.replace(path)


def _load(path: Path) -> dict[str, Any]:
    with np.load(path) as z:
        return {k: (z[k].item() if z[k].ndim == 0 else z[k]) for k in z.files}


class MissingFromCache(RuntimeError):
    """``--analyse-only`` needs a measurement that is not cached."""


@dataclass(frozen=True)
class Cache:
    """The cached records under ``root``; ``measure=False`` loads only, never measures."""

    root: Path
    measure: bool = True

    def one(self, path: Path, measure: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """Load the record at ``path``, or call ``measure(*args, **kwargs)`` (a report) and save."""
        if path.exists():
            return _load(path)
        if not self.measure:
            raise MissingFromCache(f"{path} is not cached: run without --analyse-only first.")
        record = record_of(measure(*args, **kwargs))
        _save(path, record)
        return record

    def learner(
        self, folder: Path, algo: str, env_id: str, seed: int, n_starts: int, budget: int, k: int
    ) -> tuple[dict[int, dict[str, Any]], dict[str, Any]]:
        """Return a learner's checkpoint records by step and its ``done.json`` (trained if missing).

        A run is cached whole: ``folder/done.json`` is written last (the folder is renamed into
        place), so an interrupted run is trained again.
        """
        done = folder / "done.json"
        if not done.exists():
            if not self.measure:
                raise MissingFromCache(f"{folder} is not cached: run without --analyse-only first.")
            t0 = time.perf_counter()
            records, trained = train_learner(algo, env_id, seed, n_starts, budget, k)
            tmp = folder.with_name(f".{folder.name}.tmp")
            shutil.rmtree(tmp, ignore_errors=True)
            for step, record in records.items():
                _save(tmp / f"t{step:08d}.npz", record)
            meta = {
                "trained": trained,
                "steps": sorted(records),
                "seconds": time.perf_counter() - t0,
            }
            (tmp / "done.json").write_text(json.dumps(meta))
            shutil.rmtree(folder, ignore_errors=True)
            tmp.rename(folder)
        records = {int(p.stem[1:]): _load(p) for p in sorted(folder.glob("t*.npz"))}
        return records, json.loads(done.read_text())


def measure_fixed(env: Any, policy: Any, starts: npt.NDArray[np.float64], seed: int) -> Any:
    """Measure a policy that is not trained, through the callback, on ``starts``."""
    from stable_baselines3.common.logger import Logger

    from smembed.benchmarks.train.untrained import Untrained
    from smembed.embedding.callback import SensorimotorEmbeddingCallback

    cb = SensorimotorEmbeddingCallback(env, starts=starts, seed=seed, log_figures=False)
    cb.init_callback(Untrained(policy, Logger(None, [])))
    report = cb.checkpoint()
    assert report is not None and np.allclose(report.poses, starts)
    return report


def _train_config(
    algo: str, env_id: str, seed: int, n_starts: int | None, tmp: str, **extra: Any
) -> Any:
    from smembed.benchmarks.train import TrainConfig

    return TrainConfig(
        algo=algo, env=env_id, seed=seed, n_eval_starts=n_starts, tensorboard_log=None,
        log_folder=tmp, figures=False, num_threads=1, verbose=0, **extra,
    )  # fmt: skip


def measure_untrained(
    algo: str, env_id: str, seed: int, n_starts: int | None, starts: Any, extra: dict[str, Any]
) -> Any:
    """Build ``algo`` as ``smembed train`` builds it (its entry, ``seed``) and measure it untrained.

    This is the run's checkpoint 0: the same model, callback and starts, without training.
    ``extra`` are further :class:`benchmarks.train.TrainConfig` fields (``env_kwargs``,
    ``hyperparams``).
    """
    from stable_baselines3.common.logger import Logger

    from smembed.benchmarks.train import prepare

    with tempfile.TemporaryDirectory(prefix="null-models-") as tmp:
        run = prepare(_train_config(algo, env_id, seed, n_starts, tmp, **extra))
        try:
            run.model.set_logger(Logger(None, []))
            cb = run.embedding_callback
            cb.init_callback(run.model)
            report = cb.checkpoint()
        finally:
            run.train_env.close()
    assert report is not None and np.allclose(report.poses, starts)
    return report


def train_learner(
    algo: str, env_id: str, seed: int, n_starts: int, budget: int, n_checkpoints: int
) -> tuple[dict[int, dict[str, Any]], int]:
    """Train ``algo`` with ``smembed train``'s code; return every checkpoint's record by step.

    The schedule is the suite's: ``eval_freq = budget // (n_checkpoints * n_envs)`` besides the
    checkpoints at the start and the end. Returns the records and the timesteps trained (PPO's
    last rollout may run past the budget).
    """
    from stable_baselines3.common.callbacks import BaseCallback

    from smembed.benchmarks.train import prepare, resolve

    records: dict[int, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory(prefix="null-models-") as tmp:
        config = _train_config(algo, env_id, seed, n_starts, tmp, n_timesteps=budget)
        settings = resolve(config)
        every = max(1, settings.n_timesteps // (n_checkpoints * settings.n_envs))
        run = prepare(replace(config, eval_freq=every))
        cb = run.embedding_callback

        class Capture(BaseCallback):
            """Keep the record of each new checkpoint (a replaced one overwrites its step)."""

            seen: Any = None

            def take(self) -> None:
                last = cb.last_checkpoint
                if last is not None and last is not self.seen and last.report is not None:
                    records[last.step] = record_of(last.report)
                self.seen = last

            def _on_step(self) -> bool:
                self.take()
                return True

            def _on_training_end(self) -> None:
                self.take()

        capture = Capture()
        run.callbacks.append(capture)
        run.train()
        capture.take()
    return records, int(run.model.num_timesteps)


def entry_budget(algo: str, env_id: str) -> int:
    """Return the hyperparameter entry's ``n_timesteps`` for ``algo`` on ``env_id``."""
    from smembed.benchmarks.train import resolve

    return int(resolve(_train_config(algo, env_id, 0, None, ".")).n_timesteps)


def _oracle(env: Any) -> tuple[Any, Any]:
    """Return the suite's oracle of an env's kind and the env it acts in (as the suite's)."""
    from smembed import envs
    from smembed.agents.scripted import (
        HandCodedOraclePolicy,
        ShortestPathOraclePolicy,
        WaypointOraclePolicy,
    )

    if isinstance(env.unwrapped, envs.GridWorldEnv):
        return ShortestPathOraclePolicy(env), envs.PoseObservation(env)
    if isinstance(env.unwrapped, envs.RovingEyeEnv):
        return HandCodedOraclePolicy(env), envs.PoseObservation(env)
    return WaypointOraclePolicy(env), env


def measure_world(
    cache: Cache,
    folder: Path,
    env: Any,
    seed: int,
    n_starts: int | None,
    untrained: Iterable[str],
    extra_of: dict[str, dict[str, Any]] | None = None,
    echo_draws: int = 3,
    band: int = BAND,
) -> dict[str, dict[str, Any]]:
    """Measure (or load) the references and the null models of one world and seed, by name.

    Names: ``oracle``, ``random walk``, ``band <k>``, ``pose echo <d>``, ``untrained <algo>``.
    ``extra_of[algo]`` are extra :class:`benchmarks.train.TrainConfig` fields of that learner
    (env kwargs, hyperparameters); a learner that cannot act in the env is left out.
    """
    from smembed.benchmarks.suite.trial import _band_policy
    from smembed.embedding.nulls import PoseEchoPolicy
    from smembed.embedding.rollouts import RandomPolicy

    starts = env.unwrapped.evaluation_starts(n_starts, rng=np.random.default_rng(seed))
    starts = np.asarray(starts, dtype=float)
    out: dict[str, dict[str, Any]] = {}
    oracle, oracle_env = _oracle(env)
    out["oracle"] = cache.one(
        folder / "oracle.npz", measure_fixed, oracle_env, oracle, starts, seed
    )
    walk = RandomPolicy(env.action_space, seed=seed)
    out["random walk"] = cache.one(folder / "random.npz", measure_fixed, env, walk, starts, seed)
    for k in range(band):
        policy, band_env = _band_policy(env, seed, k)
        out[f"band {k}"] = cache.one(
            folder / f"band{k:02d}.npz", measure_fixed, band_env, policy, starts, seed
        )
    for d in range(echo_draws):
        echo = PoseEchoPolicy(env.observation_space, env.action_space, seed=1000 * seed + d)
        out[f"pose echo {d}"] = cache.one(
            folder / f"echo{d}.npz", measure_fixed, env, echo, starts, seed
        )
    for algo in untrained:
        extra = (extra_of or {}).get(algo, {})
        skipped = folder / f"untrained-{algo}.skipped"  # holds why, e.g. a Box for DQN
        if skipped.exists():
            continue
        try:
            out[f"untrained {algo}"] = cache.one(
                folder / f"untrained-{algo}.npz", measure_untrained,
                algo, env.spec.id, seed, n_starts, starts, extra,
            )  # fmt: skip
        except ValueError as e:  # the algorithm cannot act in this action space
            if "action space" not in str(e):
                raise
            skipped.write_text(f"{e}\n")
    return out


# -- the mazes and the other worlds ------------------------------------------------------------
@dataclass
class Measured:
    """One measurement of the study: who, where, and its record."""

    world: str
    seed: int
    policy: str
    kind: str
    """``oracle``, ``random``, ``band``, ``untrained``, ``echo`` or ``learner``."""
    record: dict[str, Any]
    algo: str = ""
    draw: int | None = None
    timesteps: int = 0
    layout: npt.NDArray[np.float64] | None = None
    """The geodesic layout of the starts (mazes only)."""


def _kind(name: str) -> tuple[str, str, int | None]:
    """``(kind, algo, draw)`` of a :func:`measure_world` name."""
    if name == "oracle":
        return "oracle", "", None
    if name == "random walk":
        return "random", "", None
    head, _, tail = name.rpartition(" ")
    if head == "band":
        return "band", "", int(tail)
    if head == "pose echo":
        return "echo", "", int(tail)
    return "untrained", tail, None


def _as_measured(world: str, seed: int, refs: dict[str, Any], layout: Any) -> list[Measured]:
    out = []
    for name, record in refs.items():
        kind, algo, draw = _kind(name)
        policy = f"untrained {algo.upper()}" if kind == "untrained" else name
        policy = "band" if kind == "band" else "pose echo" if kind == "echo" else policy
        out.append(Measured(world, seed, policy, kind, record, algo, draw, 0, layout))
    return out


def maze_world(maze: str) -> str:
    """Return the ``world`` column of a maze."""
    return f"maze/{maze}"


def measure_maze(
    config: Config, cache: Cache, maze: str, seed: int
) -> tuple[list[Measured], list[dict[str, Any]]]:
    """Measure (or load) one maze and seed: references, nulls, learners, the geodesic layout.

    Returns the measurements and, per learner run, its ``done.json`` with the world and seed.
    """
    import gymnasium as gym

    from smembed.benchmarks.reproduce.beyond_maze import geodesic_reference
    from smembed.embedding import recipes  # noqa: F401  (registers the maze ids)

    env_id, n_starts = MAZES[maze]
    env: Any = gym.make(env_id)
    folder = cache.root / maze / f"seed{seed}"
    starts = env.unwrapped.evaluation_starts(n_starts, rng=np.random.default_rng(seed))
    geo_path = folder / "geodesic.npz"
    if not geo_path.exists():
        if not cache.measure:
            raise MissingFromCache(f"{geo_path} is not cached: run without --analyse-only first.")
        geo = geodesic_reference(env, np.asarray(starts, dtype=float))
        _save(geo_path, {"starts": starts, "layout": geo["layout"], "distances": geo["distances"]})
    layout = _load(geo_path)["layout"]
    refs = measure_world(
        cache, folder, env, seed, n_starts, config.untrained,
        echo_draws=config.echo_draws, band=config.band,
    )  # fmt: skip
    out = _as_measured(maze_world(maze), seed, refs, layout)
    runs = []
    for algo in config.learners.get(maze, ()):
        budget = config.budgets.get(f"{maze}:{algo}") or entry_budget(algo, env_id)
        run = folder / f"{algo}-{budget}-k{config.n_checkpoints}"
        records, meta = cache.learner(
            run, algo, env_id, seed, n_starts, budget, config.n_checkpoints
        )
        runs.append(
            {"world": maze_world(maze), "seed": seed, "algo": algo, "budget": budget, **meta}
        )
        for step, record in records.items():
            out.append(
                Measured(maze_world(maze), seed, algo.upper(), "learner", record, algo, None,
                         step, layout)
            )  # fmt: skip
    env.close()
    return out, runs


def measure_others(config: Config, cache: Cache) -> list[Measured]:
    """Measure (or load) the references and nulls of :data:`OTHERS` (suite v2's definitions)."""
    import gymnasium as gym

    import smembed.envs  # noqa: F401  (registers the envs)
    from smembed.benchmarks.suite.definition import load_suite

    suite = load_suite(SUITE_FILE)
    out: list[Measured] = []
    for eid in OTHERS:
        exp = suite.experiments[eid]
        env = gym.make(exp.env, **exp.env_kwargs)
        learners = [a for a in suite.algorithms if a.lower() not in exp.skip]
        extra_of = {
            a: {"env_kwargs": dict(exp.env_kwargs), "hyperparams": dict(exp.hyperparams.get(a, {}))}
            for a in learners
        }
        folder = cache.root / "others" / eid.replace("/", "-") / "seed0"
        refs = measure_world(
            cache, folder, env, 0, exp.starts, learners, extra_of,
            echo_draws=config.echo_draws, band=config.band,
        )  # fmt: skip
        out += _as_measured(eid, 0, refs, None)
        env.close()
    return out


# -- the candidates -----------------------------------------------------------------------------
def _mds(d: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    from smembed.embedding.mds import ClassicalMDS

    return np.asarray(ClassicalMDS(N_COMPONENTS).fit(d).embedding_)


def _error(reference: npt.NDArray[np.float64], points: npt.NDArray[np.float64]) -> float:
    from smembed.embedding.procrustes import procrustes

    return float(procrustes(reference, points).error)


def candidates(record: dict[str, Any], layout: npt.NDArray[np.float64] | None) -> dict[str, Any]:
    """M0-M5 of DECLARED.md from one record (M2, M3, M5 only with a geodesic ``layout``).

    The embeddings are the suite's (2-D classical MDS of the DTW and of the graded matrix);
    M4 and M5 embed the reached starts' block of the DTW matrix alone, as ``error_reached``
    does, and count 1 for the starts not reached (and 1 in all when fewer than
    ``n_components + 2`` starts reached the goal). Besides: ``E_reached`` and ``E_reached_geo``,
    that block's error alone against the true positions and the geodesic layout (None with
    fewer reached starts), to tell M4's and M5's reach term from their geometry.
    """
    poses = np.asarray(record["starts"], dtype=float)
    reached = np.asarray(record["reached"], dtype=bool)
    emb_dtw, emb_graded = _mds(record["dtw"]), _mds(record["graded"])
    out = {"M0": _error(poses, emb_dtw), "M1": _error(poses, emb_graded)}
    c = float(reached.mean())
    enough = int(reached.sum()) >= N_COMPONENTS + 2
    sub = _mds(record["dtw"][np.ix_(reached, reached)]) if enough else None
    e_reached = None if sub is None else _error(poses[reached], sub)
    out["M4"] = c * (1.0 if e_reached is None else e_reached) + (1 - c)
    extra: dict[str, Any] = {"E_reached": e_reached}
    if layout is not None:
        out["M2"] = _error(layout, emb_dtw)
        out["M3"] = _error(layout, emb_graded)
        e_geo = None if sub is None else _error(layout[reached], sub)
        out["M5"] = c * (1.0 if e_geo is None else e_geo) + (1 - c)
        extra["E_reached_geo"] = e_geo
    return {**{m: out[m] for m in CANDIDATES if m in out}, **extra}


def rows_of(measured: list[Measured]) -> list[dict[str, Any]]:
    """One CSV row per measurement: who, success, coverage, M0-M5 and both scales of each.

    ``<M>_vs_random`` is ``1 - E / E_random`` (the suite's scale), ``<M>_vs_null`` is
    ``1 - E / E_null`` with ``E_null`` the strongest null of that world and seed.
    ``check_M0`` and ``check_M1`` are how far M0 and M1 recomputed from the cached matrices are
    from the report's own ``procrustes_error`` and ``graded_error``.
    """
    rows = []
    for one in measured:
        rec = one.record
        values = candidates(rec, one.layout)
        rows.append(
            {
                "world": one.world, "seed": one.seed, "policy": one.policy, "kind": one.kind,
                "algo": one.algo, "draw": one.draw, "timesteps": one.timesteps,
                "n_starts": len(rec["reached"]), "success_rate": rec["success_rate"],
                "coverage": float(np.mean(rec["reached"])), **values,
                "check_M0": abs(values["M0"] - rec["procrustes_error"]),
                "check_M1": abs(values["M1"] - rec["graded_error"]),
            }
        )  # fmt: skip
    for group in _groups(rows, ("world", "seed")).values():
        for m in CANDIDATES:
            if m not in group[0]:
                continue
            walk = [r[m] for r in group if r["kind"] == "random"]
            null = min(r[m] for r in group if r["kind"] in NULL_KINDS)
            for r in group:
                r[f"{m}_vs_random"] = 1 - r[m] / walk[0] if walk and walk[0] > 0 else None
                r[f"{m}_vs_null"] = 1 - r[m] / null if null > 0 else None
    return rows


def _groups(rows: list[dict[str, Any]], keys: tuple[str, ...]) -> dict[tuple[Any, ...], list[Any]]:
    out: dict[tuple[Any, ...], list[Any]] = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    return out


def _who(row: dict[str, Any]) -> str:
    """Return a row's policy as the tables name it."""
    if row["kind"] == "learner":
        return f"{row['policy']} @ {row['timesteps']:,}"
    return row["policy"] + (f" #{row['draw']}" if row["draw"] is not None else "")


# -- the verdict --------------------------------------------------------------------------------
def separation(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Criterion 1 per maze, seed and candidate: the worst knower against the best null.

    The knowers are the oracle and every learner checkpoint with success >= :data:`COMPETENCE`;
    the nulls the untrained learners and the pose echoes. ``margin`` is best null minus worst
    knower (> 0: every knower below every null). For M4 and M5, ``reached_*`` compare the
    reached starts' geometry alone (``E_reached``, ``E_reached_geo``) of the knowers with that
    of the nulls that reached at least ``n_components + 2`` starts (None: no null did).
    """
    out = []
    for (world, seed), group in _groups(rows, ("world", "seed")).items():
        if not world.startswith("maze/"):
            continue
        knowers = [
            r for r in group
            if r["kind"] == "oracle" or (r["kind"] == "learner" and r["success_rate"] >= COMPETENCE)
        ]  # fmt: skip
        nulls = [r for r in group if r["kind"] in NULL_KINDS]
        for m in CANDIDATES:
            worst = max(knowers, key=lambda r: r[m])
            best = min(nulls, key=lambda r: r[m])
            out.append(
                {
                    "world": world, "seed": seed, "candidate": m,
                    "worst_knower": worst[m], "worst_knower_is": _who(worst),
                    "best_null": best[m], "best_null_is": _who(best),
                    "best_null_coverage": best["coverage"],
                    "margin": best[m] - worst[m], "held": best[m] > worst[m],
                    "n_competent_checkpoints": len(knowers) - 1,
                    "nulls_reaching": sum(
                        r["coverage"] * r["n_starts"] >= N_COMPONENTS + 2 for r in nulls
                    ),
                    "n_nulls": len(nulls),
                    **_reached_geometry(m, knowers, nulls),
                }
            )  # fmt: skip
    return out


#: The reached starts' own error behind M4 and M5.
REACHED_KEY = {"M4": "E_reached", "M5": "E_reached_geo"}


def _reached_geometry(
    m: str, knowers: list[dict[str, Any]], nulls: list[dict[str, Any]]
) -> dict[str, Any]:
    """Compare M4's or M5's reached-starts error alone: worst knower against the best null."""
    key = REACHED_KEY.get(m)
    if key is None:
        return {}
    reaching = [r for r in nulls if r.get(key) is not None]
    worst = max(r[key] for r in knowers if r.get(key) is not None)
    if not reaching:
        return {"reached_worst_knower": worst, "reached_best_null": None, "reached_held": None}
    best = min(reaching, key=lambda r: r[key])
    return {
        "reached_worst_knower": worst,
        "reached_best_null": best[key],
        "reached_best_null_is": _who(best),
        "reached_held": best[key] > worst,
    }


def verdict(rows: list[dict[str, Any]], per_seed: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Both criteria per maze and candidate (DECLARED.md); ``passes`` when both hold."""
    from smembed.benchmarks.common.tables import spearman

    out = []
    for (world, m), group in _groups(per_seed, ("world", "candidate")).items():
        failing = [
            r for r in rows
            if r["world"] == world and r["kind"] == "learner" and r["success_rate"] < COMPETENCE
        ]  # fmt: skip
        rho, n = spearman([r["success_rate"] for r in failing], [r[m] for r in failing])
        held = sum(g["held"] for g in group)
        margin = min(g["margin"] for g in group)
        constructed = sum(bool(g["held"]) and g["nulls_reaching"] == 0 for g in group)
        by_construction = m in BY_CONSTRUCTION and held > 0 and constructed == held
        tested = [g["reached_held"] for g in group if g.get("reached_held") is not None]
        out.append(
            {
                "world": world, "candidate": m, "measure": CANDIDATES[m],
                "criterion1_held": held, "n_seeds": len(group), "margin_min": margin,
                "margin_max": max(g["margin"] for g in group),
                "criterion2_rho": rho, "criterion2_n": n,
                "criterion2_held": rho is not None and rho <= RHO_MAX,
                "passes": held == len(group) and rho is not None and rho <= RHO_MAX,
                "by_construction": by_construction,
                "seeds_held_by_construction": constructed if m in BY_CONSTRUCTION else None,
                "reached_alone_held": sum(tested) if m in BY_CONSTRUCTION else None,
                "reached_alone_seeds": len(tested) if m in BY_CONSTRUCTION else None,
            }
        )  # fmt: skip
    return out


def winner(verdicts: list[dict[str, Any]]) -> tuple[str | None, dict[str, str | None]]:
    """Return the first of :data:`WINNER_ORDER` passing on every maze, and the first per maze.

    A candidate that passes only by construction (M4, M5 against nulls that never reach the
    goal) is not a winner on geometry (DECLARED.md); it is reported as such.
    """
    passing: dict[str, set[str]] = {}
    for v in verdicts:
        if v["passes"] and not v["by_construction"]:
            passing.setdefault(v["candidate"], set()).add(v["world"])
    worlds = {v["world"] for v in verdicts}
    overall = next((m for m in WINNER_ORDER if passing.get(m, set()) >= worlds), None)
    per_world = {
        w: next((m for m in WINNER_ORDER if w in passing.get(m, set())), None)
        for w in sorted(worlds)
    }
    return overall, per_world


def flags(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Flag, per world, seed and measure, a null model at or above the oracle or in the band.

    "At or above" on the geometry score is an error at or below: the best null's error <= the
    oracle's (``null_at_or_above_oracle``), or <= the worst optimal-policy band draw's
    (``null_in_or_above_band``).
    """
    out = []
    for (world, seed), group in _groups(rows, ("world", "seed")).items():
        oracle = next(r for r in group if r["kind"] == "oracle")
        band = [r for r in group if r["kind"] == "band"]
        nulls = [r for r in group if r["kind"] in NULL_KINDS]
        for m in CANDIDATES:
            if m not in oracle:
                continue
            best = min(nulls, key=lambda r: r[m])
            band_max = max(r[m] for r in band) if band else None
            out.append(
                {
                    "world": world, "seed": seed, "measure": m, "oracle": oracle[m],
                    "band_min": min(r[m] for r in band) if band else None, "band_max": band_max,
                    "best_null": best[m], "best_null_is": _who(best),
                    "random_walk": next(r[m] for r in group if r["kind"] == "random"),
                    "null_at_or_above_oracle": best[m] <= oracle[m],
                    "null_in_or_above_band": band_max is not None and best[m] <= band_max,
                }
            )  # fmt: skip
    return out


# -- the README ---------------------------------------------------------------------------------
def _f(x: Any, digits: int = 3) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def _of(k: int | None, n: int | None) -> str:
    return "-" if k is None or n is None else f"{k}/{n}"


def _verdict_section(verdicts: list[dict[str, Any]], rows: list[dict[str, Any]]) -> str:
    from smembed.benchmarks.common.tables import markdown_table

    table = markdown_table(
        ["candidate", "measure", "maze", "criterion 1: seeds held",
         "margin: best null - worst knower (min; max over seeds)",
         "criterion 2: Spearman rho (failing checkpoints)", "credits knowledge",
         "M4/M5: seeds held only by construction",
         "M4/M5: reached starts alone, knowers below reaching nulls (seeds)"],
        [
            [v["candidate"], v["measure"], v["world"], f"{v['criterion1_held']}/{v['n_seeds']}",
             f"{_f(v['margin_min'])}; {_f(v['margin_max'])}",
             f"{_f(v['criterion2_rho'], 2)} (n = {v['criterion2_n']})",
             ("yes" if v["passes"] else "no")
             + (" (by construction: no null reaches the goal)" if v["by_construction"] else ""),
             _of(v["seeds_held_by_construction"], v["criterion1_held"]),
             _of(v["reached_alone_held"], v["reached_alone_seeds"])]
            for v in sorted(verdicts, key=lambda v: (v["candidate"], v["world"]))
        ],
    )  # fmt: skip
    overall, per_world = winner(verdicts)
    said = ", ".join(f"{w}: {m or 'none'}" for w, m in per_world.items())
    lines = [
        "## Verdict (DECLARED.md's criterion)",
        "",
        f"Criterion 1: in every seed, the oracle and every learner checkpoint with success >= "
        f"{COMPETENCE:g} have a lower error than every null model (untrained learners, pose "
        "echoes). Criterion 2: over the learner checkpoints with success < "
        f"{COMPETENCE:g} (all learners and seeds pooled), Spearman's rho of success and error "
        f"<= {RHO_MAX:g}.",
        "",
        table,
        "",
        f"**Winner** (the first of {', '.join(WINNER_ORDER)} that passes on every maze, not by "
        f"construction): **{overall or 'none'}**. First passing candidate per maze: {said}.",
    ]
    for v in verdicts:
        if v["candidate"] in BY_CONSTRUCTION and v["passes"]:
            lines += [
                "",
                f"{v['candidate']} passes on {v['world']}, but its criterion 1 held only by "
                f"construction (no null reached the goal from {N_COMPONENTS + 2} starts or more) "
                "in "
                f"{_of(v['seeds_held_by_construction'], v['criterion1_held'])} of the seeds where "
                "it held; on the reached starts alone (the error behind its reach term), the "
                "oracle and the competent learners were below every null that reached the goal in "
                f"{_of(v['reached_alone_held'], v['reached_alone_seeds'])} of the seeds that had "
                "such a null.",
            ]
    if overall in BY_CONSTRUCTION:
        mine = [v for v in verdicts if v["candidate"] == overall]
        tested = sum(v["reached_alone_seeds"] for v in mine)
        failed = tested - sum(v["reached_alone_held"] for v in mine)
        lines += [
            "",
            f"So {overall} credits knowledge as DECLARED.md's criterion reads it, "
            + (
                "and the reached starts' geometry alone separates too."
                if not failed
                else f"but through its reach term: in {failed}/{tested} maze-seeds with a null "
                "that reaches the goal, that null's error over the starts it reaches is at or "
                "below the worst knower's. It supports no claim about geometry beyond "
                '"reaches the goal" (DECLARED.md).'
            ),
        ]
    if overall is None:
        lines += [
            "",
            'No candidate credits knowledge on every maze: no maze verdict of "knows more '
            'geometry" follows from any of these measures.',
        ]
    return "\n".join(lines)


def _separation_section(per_seed: list[dict[str, Any]]) -> str:
    """Criterion 1 per maze, seed and candidate: who is the worst knower and the best null."""
    from smembed.benchmarks.common.tables import markdown_table

    body = [
        [g["candidate"], g["world"], g["seed"], f"{_f(g['worst_knower'])} ({g['worst_knower_is']})",
         f"{_f(g['best_null'])} ({g['best_null_is']})", _f(g["margin"]),
         "yes" if g["held"] else "no", g["n_competent_checkpoints"],
         f"{g['nulls_reaching']}/{g['n_nulls']}"]
        for g in sorted(per_seed, key=lambda g: (g["candidate"], g["world"], g["seed"]))
    ]  # fmt: skip
    return "\n".join(
        [
            "### Criterion 1 per seed",
            "",
            markdown_table(
                [
                    "candidate",
                    "maze",
                    "seed",
                    "worst knower (who)",
                    "best null (who)",
                    "margin",
                    "held",
                    "competent learner checkpoints",
                    "nulls reaching >= 4 starts",
                ],
                body,
            ),
        ]
    )


def _flag_section(flag_rows: list[dict[str, Any]]) -> str:
    from smembed.benchmarks.common.tables import markdown_table

    body = []
    for (world,), group in _groups(
        [f for f in flag_rows if f["measure"] == "M1"], ("world",)
    ).items():
        above = sum(g["null_at_or_above_oracle"] for g in group)
        band = sum(g["null_in_or_above_band"] for g in group)
        body.append(
            [world, f"{above}/{len(group)}", f"{band}/{len(group)}",
             " ".join(_f(g["oracle"]) for g in group),
             " ".join(f"[{_f(g['band_min'])}, {_f(g['band_max'])}]" for g in group),
             " ".join(f"{_f(g['best_null'])} ({g['best_null_is']})" for g in group),
             " ".join(_f(g["random_walk"]) for g in group),
             "**cannot credit knowledge**" if above or band else "-"]
        )  # fmt: skip
    table = markdown_table(
        ["world", "seeds: a null <= oracle", "seeds: a null <= band's worst", "oracle M1",
         "band M1 [min, max]", "best null M1 (which)", "random walk M1", "flag"],
        body,
    )  # fmt: skip
    maze = []
    for (world, m), group in _groups(
        [f for f in flag_rows if f["world"].startswith("maze/")], ("world", "measure")
    ).items():
        above = sum(g["null_at_or_above_oracle"] for g in group)
        maze.append(
            [
                m,
                world,
                f"{above}/{len(group)}",
                f"{sum(g['null_in_or_above_band'] for g in group)}/{len(group)}",
            ]
        )
    maze_table = markdown_table(
        ["candidate", "maze", "seeds: a null <= oracle", "seeds: a null <= band's worst"],
        sorted(maze),
    )
    return "\n".join(
        [
            "## Where the suite's measure cannot credit knowledge",
            "",
            "Per world, on the suite's current measure (M1, the graded error): is a null model's "
            "error at or below the oracle's (its geometry score at or above), or at or below the "
            "worst draw of the optimal-policy band? Values per seed, in seed order.",
            "",
            table,
            "",
            "On the mazes, the same for every candidate:",
            "",
            maze_table,
        ]
    )


def _policy_section(rows: list[dict[str, Any]]) -> str:
    """Per maze: each policy's success and M0-M5, mean ± sd over seeds (learners: final)."""
    from smembed.benchmarks.common.tables import markdown_table, mean_sd

    parts = []
    for (world,), group in _groups(
        [r for r in rows if r["world"].startswith("maze/")], ("world",)
    ).items():
        final: dict[tuple[str, int], int] = {}
        for r in group:
            if r["kind"] == "learner":
                key = (r["policy"], r["seed"])
                final[key] = max(final.get(key, 0), r["timesteps"])
        kept = [
            r for r in group
            if r["kind"] != "learner" or r["timesteps"] == final[(r["policy"], r["seed"])]
        ]  # fmt: skip
        body = []
        for (policy,), mine in _groups(kept, ("policy",)).items():
            label = f"{policy} (final)" if mine[0]["kind"] == "learner" else policy
            draws = len(mine) // len({r["seed"] for r in mine})
            label += f" ({draws} draws)" if draws > 1 else ""
            body.append(
                [label, mean_sd([r["success_rate"] for r in mine])]
                + [mean_sd([r[m] for r in mine]) for m in CANDIDATES]
            )
        parts += [f"### {world}", "", markdown_table(["policy", "success", *CANDIDATES], body), ""]
    return "\n".join(["## Every policy on the mazes (mean ± sd over seeds and draws)", "", *parts])


def _learner_section(rows: list[dict[str, Any]], runs: list[dict[str, Any]]) -> str:
    from smembed.benchmarks.common.tables import markdown_table

    body = []
    for (world, policy), mine in _groups(
        [r for r in rows if r["kind"] == "learner"], ("world", "policy")
    ).items():
        finals, firsts = [], []
        for curve in _groups(mine, ("seed",)).values():
            curve.sort(key=lambda r: r["timesteps"])
            finals.append(_f(curve[-1]["success_rate"], 2))
            ok = [r["timesteps"] for r in curve if r["success_rate"] >= COMPETENCE]
            firsts.append(f"{ok[0]:,}" if ok else "never")
        trained = sorted(
            {r["trained"] for r in runs if (r["world"], r["algo"]) == (world, policy.lower())}
        )
        minutes = [
            r["seconds"] / 60 for r in runs if (r["world"], r["algo"]) == (world, policy.lower())
        ]
        body.append(
            [world, policy, ", ".join(f"{t:,}" for t in trained), " ".join(finals),
             " ".join(firsts), f"{np.mean(minutes):.1f}"]
        )  # fmt: skip
    return "\n".join(
        [
            "## The learners",
            "",
            markdown_table(
                [
                    "maze",
                    "learner",
                    "timesteps trained",
                    "final success per seed",
                    f"first checkpoint with success >= {COMPETENCE:g}",
                    "minutes per run (mean)",
                ],
                body,
            ),
        ]
    )


def _checks_section(rows: list[dict[str, Any]]) -> str:
    """Say how far the recomputed M0/M1 are from the reports, and checkpoint 0 from the nulls."""
    gap = max(max(r["check_M0"], r["check_M1"]) for r in rows)
    diffs = []
    for group in _groups(rows, ("world", "seed")).values():
        for r in group:
            if r["kind"] == "learner" and r["timesteps"] == 0:
                null = [u for u in group if u["kind"] == "untrained" and u["algo"] == r["algo"]]
                if null:
                    diffs.append(max(abs(r[m] - null[0][m]) for m in ("M0", "M1")))
    same = f"{max(diffs):.2g} (over {len(diffs)} runs)" if diffs else "- (no run trained)"
    twins: dict[tuple[str, str, str], list[bool]] = {}
    for (world, _), group in _groups(rows, ("world", "seed")).items():
        nulls = [r for r in group if r["kind"] in NULL_KINDS]
        for i, a in enumerate(nulls):
            for b in nulls[i + 1 :]:
                equal = all(a[m] == b[m] for m in ("M0", "M1", "success_rate"))
                twins.setdefault((world, _who(a), _who(b)), []).append(equal)
    alike = [
        f"{a} = {b} on {w} ({sum(v)}/{len(v)} seeds)" for (w, a, b), v in twins.items() if any(v)
    ]
    return "\n".join(
        [
            "## Checks",
            "",
            f"- M0 and M1 recomputed from the cached matrices against the reports' own "
            f"`procrustes_error` and `graded_error`: largest difference {gap:.2g}.",
            f"- Checkpoint 0 of each training run against the same learner built and measured "
            f"without training (the untrained null): largest difference in M0 or M1 {same}.",
            "- Null models that measured exactly alike (the same M0, M1 and success: the same "
            "network, built from the same seed with the same layers): "
            + ("; ".join(alike) if alike else "none")
            + ".",
        ]
    )


def _setup_section(config: Config, rows: list[dict[str, Any]]) -> str:
    mazes = []
    for maze in config.mazes:
        env_id, n = MAZES[maze]
        mazes.append(
            f"- `{maze_world(maze)}`: `{env_id}`, {n} starts per seed "
            f"(`evaluation_starts({n}, rng=default_rng(seed))`), seeds "
            f"{', '.join(map(str, config.seeds))}; learners trained: "
            f"{', '.join(a.upper() for a in config.learners.get(maze, ())) or 'none'}, each "
            f"measured at {config.n_checkpoints} evenly spaced checkpoints besides the start and "
            "the end; untrained nulls: "
            f"{', '.join(a.upper() for a in config.untrained)}."
        )
    others = sorted(
        {(r["world"], r["n_starts"]) for r in rows if not r["world"].startswith("maze/")}
    )
    untrained = _groups([r for r in rows if r["kind"] == "untrained"], ("world",))
    for world, n in others:
        names = ", ".join(sorted(r["algo"].upper() for r in untrained.get((world,), [])))
        mazes.append(
            f"- `{world}` (suite v2's definition): seed 0, {n} starts; untrained: {names}."
        )
    return "\n".join(
        [
            "## What was measured",
            "",
            *mazes,
            f"- Everywhere: the oracle, the random walk, {config.band} optimal-policy band draws "
            f"(the suite's), {config.echo_draws} pose echoes per seed "
            "(`embedding.nulls.PoseEchoPolicy`, seeds `1000 * seed + draw`), each learner's "
            "freshly built model (`benchmarks.train.prepare` with its hyperparameter entry and "
            "the seed, measured before any update: its checkpoint 0). Every measurement is the "
            "suite's (`SensorimotorEmbeddingCallback`, `log_figures=False`: DTW over the motor "
            "vectors, 2-D classical MDS, Procrustes; the graded distance for M1).",
            "- Null models (DECLARED.md): the untrained learners and the pose echoes. The random "
            "walk is the scale's anchor (`1 - E / E_random`), not counted as a null; the band is "
            "a reference.",
            "- Columns of `measurements.csv`: "
            + ", ".join(f"{m} {d}" for m, d in CANDIDATES.items())
            + "; `<M>_vs_random` = 1 - E / E_random and `<M>_vs_null` = 1 - E / E_null (the "
            "strongest null of the world and seed).",
        ]
    )


NOTES = """## How DECLARED.md was read

- "Every competent learner (success rate >= 0.9 where read)": every learner checkpoint whose
  success rate is >= 0.9 counts, with the oracle, as a knower; criterion 1 asks the worst of them
  to be below the best null of the same seed. Criterion 2 pools every learner checkpoint with
  success < 0.9 (checkpoint 0 included) over learners and seeds, on the raw error.
- M4 and M5 count a start not taken to the goal as not recovered; fewer than `n_components + 2`
  = 4 reached starts give 1. A null that never reaches the goal scores 1 there by construction;
  a pass where no null reaches the goal from 4 starts or more is marked "by construction" and is
  not a winner on geometry.
- The flag compares the best null's error with the oracle's and with the worst band draw's
  (a null inside the band, or above it, is at least as good as some optimal policy).
- The budgets are the hyperparameter entries' `n_timesteps` unless the command gives
  `--budget maze:algo:N`; they were chosen on the learners' success alone, never on a null's or
  a candidate's number.
- DECLARED.md counts each learner's untrained policy as a null of its own; built from the same
  seed with the same layers, some are the same network (the Checks list them), so the nulls
  per seed are fewer distinct policies than their count.

## What the suite would need for each candidate

- M4 is `coverage * error_reached + (1 - coverage)` from two columns every report already
  carries (`EmbeddingReport.measures`: `coverage`, `error_reached`; only the threshold differs:
  `error_reached` needs 3 reached starts, M4 counts fewer than 4 as 1): no env support and no
  extra cost per checkpoint. M5 is the same with the reached block's Procrustes against the
  geodesic layout.
- M2, M3 and M5 need a geodesic layout of every experiment's starts: on the mazes
  `geodesic_reference` (Isomap over the starts and a 0.1 m grid of free positions), once per
  experiment and seed, not per checkpoint; per checkpoint one more Procrustes fit of an
  embedding the measurement already has. Worlds without walls have no layout to add (it is the
  true positions)."""


def readme(config: Config, rows: list[dict[str, Any]], per_seed: list[dict[str, Any]],
           verdicts: list[dict[str, Any]], flag_rows: list[dict[str, Any]],
           runs: list[dict[str, Any]], seconds: float) -> str:  # fmt: skip
    """Return the README of ``results/null-models``: every number from the rows of the CSVs."""
    parts = [
        "# Null models and a measure that credits knowledge (issue 33)",
        "",
        f"Generated by `{command_line(config)}` (this analysis: {seconds:.0f} s; what the cache "
        "held was not measured again). The null models, candidates and criterion were declared "
        "before any result in [DECLARED.md](DECLARED.md). Files: `measurements.csv` (one row per "
        "measurement), `separation.csv` (criterion 1 per maze, seed and candidate), "
        "`verdict.csv`, `flags.csv`, `learners.csv`; the distance matrices in `cache/` "
        "(git-ignored).",
        "",
        _setup_section(config, rows),
    ]
    if verdicts:
        parts += ["", _verdict_section(verdicts, rows), "", _separation_section(per_seed)]
    parts += ["", _flag_section(flag_rows)]
    if any(r["world"].startswith("maze/") for r in rows):
        parts += ["", _policy_section(rows)]
    if runs:
        parts += ["", _learner_section(rows, runs)]
    parts += ["", _checks_section(rows), "", NOTES, ""]
    return "\n".join(parts)


# -- the script ---------------------------------------------------------------------------------
def command_line(config: Config) -> str:
    """Return the command that runs ``config`` (every setting spelled out)."""
    words = ["python scripts/null_models.py", "--mazes", *config.mazes]
    words += ["--seeds", *map(str, config.seeds)]
    words += ["--learners", *(f"{m}={','.join(a)}" for m, a in config.learners.items())]
    words += ["--untrained", *config.untrained]
    if config.budgets:
        words += ["--budget", *(f"{k}:{v}" for k, v in config.budgets.items())]
    words += ["--echo-draws", str(config.echo_draws), "--checkpoints", str(config.n_checkpoints)]
    words += ["--band", str(config.band)]
    words += [] if config.others else ["--no-others"]
    words += [] if config.out == Config.out else ["--out", config.out]
    return " ".join(words)


def main(config: Config, analyse: bool = True) -> dict[str, Any]:
    """Measure what the cache lacks, then (``analyse``) write the CSVs and the README.

    Returns
    -------
    dict
        ``rows``, ``verdict``, ``winner`` (None: none passes), ``per_maze`` (the first passing
        candidate of each maze), ``flags`` and ``out`` (the folder).
    """
    from smembed.benchmarks.common.tables import write_csv

    t0 = time.perf_counter()
    _check_config(config)
    _quiet()
    out = Path(config.out)
    cache = Cache(out / "cache", measure=config.measure)
    measured: list[Measured] = []
    runs: list[dict[str, Any]] = []
    for maze in config.mazes:
        for seed in config.seeds:
            got, ran = measure_maze(config, cache, maze, seed)
            measured += got
            runs += ran
    if config.others:
        measured += measure_others(config, cache)
    if not analyse:
        return {"out": out, "rows": []}
    rows = rows_of(measured)
    per_seed = separation(rows)
    verdicts = verdict(rows, per_seed)
    flag_rows = flags(rows)
    write_csv(out / "measurements.csv", rows)
    write_csv(out / "separation.csv", per_seed)
    write_csv(out / "verdict.csv", verdicts)
    write_csv(out / "flags.csv", flag_rows)
    write_csv(out / "learners.csv", runs)
    text = readme(config, rows, per_seed, verdicts, flag_rows, runs, time.perf_counter() - t0)
    (out / "README.md").write_text(text)
    overall, per_maze = winner(verdicts)
    return {"rows": rows, "verdict": verdicts, "winner": overall, "per_maze": per_maze,
            "flags": flag_rows, "out": out}  # fmt: skip


def _check_config(config: Config) -> None:
    for maze in (*config.mazes, *config.learners):
        if maze not in MAZES:
            raise ValueError(f"--mazes and --learners name mazes in {sorted(MAZES)}; got {maze!r}.")
    for key in config.budgets:
        maze, _, algo = key.partition(":")
        if maze not in MAZES or not algo:
            raise ValueError(
                f"--budget must be MAZE:ALGO:N with MAZE in {sorted(MAZES)}; got {key!r}."
            )
    if config.echo_draws < 1 or config.n_checkpoints < 1 or config.band < 0:
        raise ValueError("--echo-draws and --checkpoints must be >= 1 and --band >= 0.")


def _parse(argv: list[str] | None = None) -> tuple[Config, bool]:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    d = Config()
    p.add_argument("--mazes", nargs="*", default=list(d.mazes), choices=sorted(MAZES))
    p.add_argument("--seeds", nargs="+", type=int, default=list(d.seeds))
    p.add_argument(
        "--learners",
        nargs="*",
        metavar="MAZE=ALGO,ALGO",
        default=[f"{m}={','.join(a)}" for m, a in d.learners.items()],
    )
    p.add_argument("--untrained", nargs="*", default=list(d.untrained))
    given = [f"{k}:{v}" for k, v in d.budgets.items()]
    p.add_argument("--budget", nargs="*", default=given, metavar="MAZE:ALGO:N")
    p.add_argument("--echo-draws", type=int, default=d.echo_draws)
    p.add_argument("--checkpoints", type=int, default=d.n_checkpoints)
    p.add_argument("--band", type=int, default=d.band)
    p.add_argument("--no-others", action="store_true", help="skip the grid and eye experiments")
    p.add_argument("--out", default=d.out)
    p.add_argument("--analyse-only", action="store_true", help="tables from the cache only")
    p.add_argument("--measure-only", action="store_true", help="fill the cache, write nothing")
    a = p.parse_args(argv)
    learners = {}
    for item in a.learners:
        maze, _, algos = item.partition("=")
        learners[maze] = tuple(x for x in algos.split(",") if x)
    budgets = {}
    for item in a.budget:
        key, _, n = item.rpartition(":")
        budgets[key] = int(n)
    config = Config(
        mazes=tuple(a.mazes), seeds=tuple(a.seeds), learners=learners,
        untrained=tuple(a.untrained), budgets=budgets, echo_draws=a.echo_draws,
        n_checkpoints=a.checkpoints, band=a.band, others=not a.no_others, out=a.out,
        measure=not a.analyse_only,
    )  # fmt: skip
    return config, not a.measure_only


if __name__ == "__main__":
    config, analyse = _parse()
    result = main(config, analyse=analyse)
    if analyse:
        print(f"winner: {result['winner']}; per maze: {result['per_maze']}; wrote {result['out']}")
