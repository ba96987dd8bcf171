"""The measures experiment's run: the checkpoints, collected once and cached, and their scores."""

from __future__ import annotations

import concurrent.futures
import hashlib
import json
import multiprocessing
import pickle
import signal
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import write_csv
from smembed.benchmarks.reproduce._grid import evaluation_starts, resolve_layout
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.benchmarks.reproduce.measures.analysis import ALGOS, _summary, judge

LAYOUTS = ("open", "barrier", "four-rooms", "u-maze")


class _Recorder:
    """SB3 callback (built lazily, so importing this module needs no SB3): keeps rollouts."""

    @staticmethod
    def make(env: Any, starts: np.ndarray, every: int) -> Any:
        from stable_baselines3.common.callbacks import BaseCallback

        from smembed.embedding.rollouts import rollout

        class Recorder(BaseCallback):
            def __init__(self) -> None:
                super().__init__()
                self.rows: list[dict[str, Any]] = []

            def _record(self) -> None:
                trajs = rollout(self.model, env, starts)
                self.rows.append(
                    {
                        "timesteps": int(self.num_timesteps),
                        "actions": [a[0].astype(np.int8) for a in trajs.actions],
                        "reached": trajs.reached[:, 0].copy(),
                        "lengths": trajs.lengths[:, 0].copy(),
                    }
                )

            def _on_training_start(self) -> None:
                self._record()

            def _on_step(self) -> bool:
                if self.n_calls % every == 0:
                    self._record()
                return True

            def _on_training_end(self) -> None:
                self._record()  # the parameters after the last update

        return Recorder()


def _budget(config: ReproduceConfig) -> dict[str, Any]:
    return {
        "n_timesteps": 512 if config.quick else 5000,
        "n_checkpoints": 2 if config.quick else 6,
        "lspi_samples": 2000 if config.quick else 20_000,
        "n_starts": 16 if config.quick else 50,
    }


def _layouts(config: ReproduceConfig) -> list[tuple[str, tuple[str, ...]]]:
    specs: tuple[str, ...] = LAYOUTS if config.layout is None else (config.layout,)
    if config.quick and config.layout is None:
        specs = LAYOUTS[:1]
    return [resolve_layout(s) for s in specs]


def _train(
    algo: str, rows: tuple[str, ...], seed: int, budget: dict[str, Any]
) -> list[dict[str, Any]]:
    """Train one (layout, algo, seed) on one torch thread and return its checkpoints.

    One thread whether or not other trainings run beside it (``--jobs``), so that the
    checkpoints do not depend on ``--jobs`` (a reduction split over threads may round otherwise).
    """
    import gymnasium as gym

    from smembed.benchmarks.train import TrainConfig, load_hyperparams, prepare
    from smembed.embedding.callback import checkpoint_every

    lspi = algo == "lspi"
    n = budget["lspi_samples"] if lspi else budget["n_timesteps"]
    n_envs = 1 if lspi else int(load_hyperparams(algo, "GridWorld-v0").get("n_envs", 1))
    every = 1 if lspi else checkpoint_every(n, n_envs, budget["n_checkpoints"])
    with tempfile.TemporaryDirectory() as tmp:
        prepared = prepare(
            TrainConfig.quiet(
                tmp, algo=algo, env="GridWorld-v0", seed=seed, n_timesteps=n, eval_freq=10**9,
                env_kwargs={"layout": list(rows)}, num_threads=1,
            )
        )  # fmt: skip
        env = gym.make("GridWorld-v0", layout=list(rows))
        # the same starts for every algorithm and seed (drawn with seed 0)
        starts = evaluation_starts(env, budget["n_starts"], 0)
        recorder = _Recorder.make(env, starts, every)
        prepared.callbacks.append(recorder)
        prepared.train()
    return list(recorder.rows)


def _ignore_sigint() -> None:
    """Ignore Ctrl-C in a training process (the group gets it; the parent stops the process)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _save(path: Path, run: list[dict[str, Any]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_suffix(".tmp")
    with open(part, "wb") as f:
        pickle.dump(run, f)
    part.replace(path)  # never a half-written cache file


def collect(config: ReproduceConfig, cache: Path) -> list[dict[str, Any]]:
    """Every checkpoint of every (layout, algo, seed); each run is cached once trained.

    A run's file in ``cache`` is keyed by its layout's rows, algorithm, seed and budget, so a
    run with more seeds or layouts trains only what is missing, and an interrupted one keeps
    what it finished. With ``config.jobs > 1`` the missing runs train in that many processes
    (spawned); the checkpoints are the same (each run is seeded).
    """
    budget = _budget(config)
    tasks = [(name, rows, algo, s) for name, rows in _layouts(config) for algo in ALGOS
             for s in range(config.seeds)]  # fmt: skip
    paths = []
    for _, rows, algo, seed in tasks:
        key = json.dumps([rows, algo, seed, budget], sort_keys=True)
        paths.append(cache / f"{algo}-{seed}-{hashlib.sha1(key.encode()).hexdigest()[:12]}.pkl")
    missing = [i for i, p in enumerate(paths) if not p.exists()]
    if config.jobs > 1 and len(missing) > 1:
        ctx = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(
            config.jobs, mp_context=ctx, initializer=_ignore_sigint
        ) as pool:
            futures = {
                pool.submit(_train, tasks[i][2], tasks[i][1], tasks[i][3], budget): i
                for i in missing
            }
            try:
                done = concurrent.futures.as_completed(futures)
                for future in config.progress_bar(done, "measures (training)", total=len(futures)):
                    _save(paths[futures[future]], future.result())
            except BaseException:  # a signal: the trainings in flight stop now, not at their end
                pool.shutdown(wait=False, cancel_futures=True)
                for child in multiprocessing.active_children():
                    child.terminate()
                raise
    else:
        for i in config.progress_bar(missing, desc="measures (training)"):
            _save(paths[i], _train(tasks[i][2], tasks[i][1], tasks[i][3], budget))
    out: list[dict[str, Any]] = []
    for (name, rows, algo, seed), path in zip(tasks, paths, strict=True):
        with open(path, "rb") as f:
            run: list[dict[str, Any]] = pickle.load(f)
        for k, row in enumerate(run):
            out.append({"layout": name, "rows": rows, "algo": algo, "seed": seed,
                        "checkpoint": k, "n_starts": budget["n_starts"], **row})  # fmt: skip
    return out


def score(checkpoints: list[dict[str, Any]], candidates: list[str]) -> list[dict[str, Any]]:
    """Each checkpoint's optimality, coverage and every candidate's error and aliased share."""
    import gymnasium as gym

    from smembed import envs  # noqa: F401  (registers GridWorld-v0)
    from smembed.embedding.distances import trajectory_distances
    from smembed.embedding.pipeline import aliased_share, embed_distances

    worlds: dict[tuple[str, ...], Any] = {}
    memo: dict[bytes, dict[str, float]] = {}
    rows = []
    for c in checkpoints:
        if c["rows"] not in worlds:
            env = gym.make("GridWorld-v0", layout=list(c["rows"]))
            starts = evaluation_starts(env, c["n_starts"], 0)  # the starts collect measured
            base: Any = env.unwrapped
            worlds[c["rows"]] = (base, starts, base.shortest_path_lengths(starts))
        env, starts, shortest = worlds[c["rows"]]
        reached, lengths = np.asarray(c["reached"]), np.asarray(c["lengths"])
        spl = reached * shortest / np.maximum(np.maximum(lengths, shortest), 1)
        row = {k: c[k] for k in ("layout", "algo", "seed", "checkpoint", "timesteps")}
        row.update(optimality=float(np.mean(spl)), coverage=float(np.mean(reached)))
        digest = hashlib.sha1(repr(c["rows"]).encode() + reached.tobytes())
        for a in c["actions"]:
            digest.update(a.tobytes() + b"|")
        key = digest.digest()
        if key not in memo:
            # Distances between the distinct (sequence, reached) pairs only: an untrained policy
            # sends many starts along the same actions.
            keys = [
                a.tobytes() + bytes([bool(r)]) for a, r in zip(c["actions"], reached, strict=True)
            ]
            first = {k: i for i, k in reversed(list(enumerate(keys)))}
            unique = sorted(set(first.values()))
            where = {keys[i]: j for j, i in enumerate(unique)}
            inv = np.array([where[k] for k in keys])
            zero = np.zeros((1, 2))
            seqs = [np.vstack([env.motor_vectors(c["actions"][i]), zero]) for i in unique]
            values: dict[str, float] = {}
            for name in candidates:
                if len(unique) > 1:
                    du = trajectory_distances(seqs, name, reached=reached[unique])
                else:
                    du = np.zeros((1, 1))
                d = du[np.ix_(inv, inv)]
                report = embed_distances(d, starts, method=name)
                values[f"error:{name}"] = report.procrustes_error
                values[f"aliased:{name}"] = float(aliased_share(d, starts) or 0.0)
            memo[key] = values
        row.update(memo[key])
        rows.append(row)
    return rows


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Collect (or load) the checkpoints, score every candidate, judge, draw, summarise."""
    # the figures need matplotlib: imported to draw, not with the package
    from smembed.benchmarks.reproduce.measures.figures import _figure
    from smembed.embedding.distances import DISTANCES, GRADED
    from smembed.embedding.figures import save_figure

    candidates = list(DISTANCES)
    checkpoints = collect(config, out / "cache")
    scored = score(checkpoints, candidates)
    verdicts = judge(scored, candidates)
    write_csv(out / "measures.csv", verdicts)
    write_csv(out / "measures_checkpoints.csv", scored)
    save_figure(_figure(scored, GRADED), out / "measures.png", palette=True)
    return _summary(scored, verdicts, _budget(config), GRADED)
