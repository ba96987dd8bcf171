"""A graded measure chosen by a criterion declared before the results: every candidate distance.

The paper's error mostly says "did every start arrive" (issue 10). This experiment looks for a
trajectory distance (and a treatment of the trajectories that did not arrive) whose error falls
steadily as the policy improves, and scores every candidate on the same trajectories:

1. **Checkpoints, collected once.** LSPI, DQN, PPO and A2C (``benchmarks/hyperparams/``) train
   on every layout and seed; at evenly spaced checkpoints (LSPI: every policy iteration) the
   greedy policy is rolled out from every start and its actions, whether each start reached the
   goal and its optimality (SPL) are kept. They are cached in ``cache/`` beside the results
   (keyed by the configuration), so a second run scores without training.
2. **Every candidate** of :data:`embedding.distances.DISTANCES` (the paper's ``dtw`` and every
   other, each also as ``-cut``) turns each checkpoint's action sequences (motor vectors) and
   reached flags into a distance matrix; 2-D classical MDS and Procrustes against the true
   starts give its error. No candidate sees poses or policy quality.
3. **The criterion** (:data:`CRITERION`, written into the summary before any number) decides.

Files: ``measures.csv`` (one row per candidate: the criterion's numbers and whether it held),
``measures_checkpoints.csv`` (layout, algo, seed, checkpoint, optimality, coverage and every
candidate's error and aliased share), ``measures.png`` (error against optimality for the paper's
DTW and the graded distance).
"""

from __future__ import annotations

import concurrent.futures
import hashlib
import json
import multiprocessing
import pickle
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table, mean_sd, write_csv
from smembed.benchmarks.reproduce._grid import resolve_layout
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary
from smembed.embedding.figures import DPI, save_figure

CLAIM = (
    "Not in the paper: a trajectory distance whose Procrustes error falls steadily as the policy "
    "improves, also while some starts still fail, and does not alias run-length variants."
)
LAYOUTS = ("open", "barrier", "four-rooms", "u-maze")
ALGOS = ("lspi", "dqn", "ppo", "a2c")
RHO_FAILING, RHO_ALL = -0.6, -0.8
CRITERION = (
    "Declared before any result was seen. Over the checkpoints of LSPI, DQN, PPO and A2C on "
    "every layout and seed: for each layout, Spearman's rho between optimality (SPL) and the "
    "candidate's Procrustes error over the pooled checkpoints (all algorithms and seeds) where "
    f"some start fails, and over all checkpoints; the candidate meets the criterion when the "
    f"mean over layouts is <= {RHO_FAILING} (some start fails) and <= {RHO_ALL} (all), and its "
    "mean error at the final checkpoints on the `open` layout is no higher than that of the "
    "paper's DTW on the same trajectories. Admissible: the candidates use the action sequences "
    "(motor vectors) and whether each reached the goal, nothing else."
)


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


def _starts(env: Any, n: int) -> np.ndarray:
    """``n`` starts of the layout, the same for every algorithm and seed (drawn with seed 0)."""
    base = env.unwrapped
    every = np.asarray(base.evaluation_starts(), dtype=np.float64)
    if n >= len(every):
        return every
    return np.asarray(base.evaluation_starts(n, rng=np.random.default_rng(0)), dtype=np.float64)


def _train(
    algo: str, rows: tuple[str, ...], seed: int, budget: dict[str, Any]
) -> list[dict[str, Any]]:
    """Train one (layout, algo, seed) on one torch thread and return its checkpoints.

    One thread whether or not other trainings run beside it (``--jobs``), so that the
    checkpoints do not depend on ``--jobs`` (a reduction split over threads may round otherwise).
    """
    import gymnasium as gym

    from smembed.benchmarks.train import TrainConfig, load_hyperparams, prepare

    lspi = algo == "lspi"
    n = budget["lspi_samples"] if lspi else budget["n_timesteps"]
    n_envs = 1 if lspi else int(load_hyperparams(algo, "GridWorld-v0").get("n_envs", 1))
    every = 1 if lspi else max(1, n // (budget["n_checkpoints"] * n_envs))
    with tempfile.TemporaryDirectory() as tmp:
        prepared = prepare(
            TrainConfig(
                algo=algo, env="GridWorld-v0", seed=seed, n_timesteps=n, eval_freq=10**9,
                env_kwargs={"layout": list(rows)}, tensorboard_log=None, log_folder=tmp,
                figures=False, verbose=0, num_threads=1,
            )
        )  # fmt: skip
        env = gym.make("GridWorld-v0", layout=list(rows))
        starts = _starts(env, budget["n_starts"])
        recorder = _Recorder.make(env, starts, every)
        prepared.callbacks.append(recorder)
        prepared.train()
    return list(recorder.rows)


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
        with concurrent.futures.ProcessPoolExecutor(config.jobs, mp_context=ctx) as pool:
            futures = {
                pool.submit(_train, tasks[i][2], tasks[i][1], tasks[i][3], budget): i
                for i in missing
            }
            done = concurrent.futures.as_completed(futures)
            for future in config.progress_bar(done, "measures (training)", total=len(futures)):
                _save(paths[futures[future]], future.result())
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
            starts = _starts(env, c["n_starts"])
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


def _rho(q: np.ndarray, e: np.ndarray) -> float | None:
    from scipy.stats import spearmanr

    if len(q) < 3 or np.ptp(q) == 0 or np.ptp(e) == 0:
        return None
    return float(spearmanr(q, e).statistic)


def judge(scored: list[dict[str, Any]], candidates: list[str]) -> list[dict[str, Any]]:
    """Compute the criterion's numbers per candidate (:data:`CRITERION`)."""
    layouts = list(dict.fromkeys(r["layout"] for r in scored))
    finals = _finals(scored)
    reference = "open" if "open" in layouts else layouts[0]
    out = []
    for name in candidates:
        col = f"error:{name}"
        per_fail: dict[str, float | None] = {}
        per_all: dict[str, float | None] = {}
        for layout in layouts:
            mine = [r for r in scored if r["layout"] == layout]
            failing = [r for r in mine if r["coverage"] < 1]
            per_fail[layout] = _rho(
                np.array([r["optimality"] for r in failing]), np.array([r[col] for r in failing])
            )
            per_all[layout] = _rho(
                np.array([r["optimality"] for r in mine]), np.array([r[col] for r in mine])
            )
        fail = [v for v in per_fail.values() if v is not None]
        all_ = [v for v in per_all.values() if v is not None]
        final = [r[col] for r in finals if r["layout"] == reference]
        out.append(
            {
                "candidate": name,
                "rho_failing": float(np.mean(fail)) if fail else None,
                "rho_all": float(np.mean(all_)) if all_ else None,
                **{f"rho_failing:{k}": v for k, v in per_fail.items()},
                **{f"rho_all:{k}": v for k, v in per_all.items()},
                "final_error_reference": float(np.mean(final)),
                "final_aliased_share": float(np.mean([r[f"aliased:{name}"] for r in finals])),
                "reference_layout": reference,
                "n_failing_checkpoints": sum(r["coverage"] < 1 for r in scored),
                "n_checkpoints": len(scored),
            }
        )
    dtw_final = next(r["final_error_reference"] for r in out if r["candidate"] == "dtw")
    for r in out:
        r["held"] = bool(
            r["rho_failing"] is not None
            and r["rho_all"] is not None
            and r["rho_failing"] <= RHO_FAILING
            and r["rho_all"] <= RHO_ALL
            and r["final_error_reference"] <= dtw_final + 1e-12
        )
    return out


def _finals(scored: list[dict[str, Any]]) -> list[dict[str, Any]]:
    last: dict[tuple[str, str, int], dict[str, Any]] = {}
    for r in scored:
        last[r["layout"], r["algo"], r["seed"]] = r  # rows are in checkpoint order
    return list(last.values())


def run(config: ReproduceConfig, out: Path) -> Summary:
    """Collect (or load) the checkpoints, score every candidate, judge, draw, summarise."""
    from smembed.embedding.distances import DISTANCES, GRADED

    candidates = list(DISTANCES)
    checkpoints = collect(config, out / "cache")
    scored = score(checkpoints, candidates)
    verdicts = judge(scored, candidates)
    write_csv(out / "measures.csv", verdicts)
    write_csv(out / "measures_checkpoints.csv", scored)
    save_figure(_figure(scored, GRADED), out / "measures.png", palette=True)
    return _summary(scored, verdicts, config, GRADED)


def _figure(scored: list[dict[str, Any]], graded: str) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), dpi=DPI)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.85, wspace=0.25)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, name in zip(axes, ("dtw", graded), strict=True):
        for fails, color, label in ((True, "tab:red", "some start fails"),
                                    (False, "tab:blue", "every start arrives")):  # fmt: skip
            mine = [r for r in scored if (r["coverage"] < 1) == fails]
            ax.scatter([r["optimality"] for r in mine], [r[f"error:{name}"] for r in mine],
                       s=8, alpha=0.5, color=color, label=label)  # fmt: skip
        ax.set_xlabel("optimality (SPL)")
        ax.set_title(f"{name}{' (the paper)' if name == 'dtw' else ' (graded)'}", fontsize="medium")
        ax.set_xlim(-0.03, 1.03)
    axes[0].set_ylabel("Procrustes error")
    axes[0].set_ylim(0, 1.05)
    axes[0].legend(fontsize="small")
    fig.suptitle(
        "Every checkpoint of LSPI, DQN, PPO and A2C on every layout and seed", fontsize="medium"
    )
    return fig


def _summary(
    scored: list[dict[str, Any]],
    verdicts: list[dict[str, Any]],
    config: ReproduceConfig,
    graded: str,
) -> Summary:
    layouts = list(dict.fromkeys(r["layout"] for r in scored))
    met = [v["candidate"] for v in verdicts if v["held"]]
    by_name = {v["candidate"]: v for v in verdicts}
    g, d = by_name[graded], by_name["dtw"]

    def fmt(x: float | None) -> str:
        return "-" if x is None else f"{x:+.2f}"

    table = markdown_table(
        ["candidate", "rho, some start fails (mean over layouts)", "rho, all checkpoints",
         *(f"rho fails / all: {x}" for x in layouts),
         f"final error ({g['reference_layout']})", "final aliased share", "criterion"],
        [
            [v["candidate"] + (" (paper)" if v["candidate"] == "dtw" else "")
             + (" **graded**" if v["candidate"] == graded else ""),
             fmt(v["rho_failing"]), fmt(v["rho_all"]),
             *(f"{fmt(v[f'rho_failing:{x}'])} / {fmt(v[f'rho_all:{x}'])}" for x in layouts),
             v["final_error_reference"], v["final_aliased_share"],
             "met" if v["held"] else "not met"]
            for v in sorted(verdicts, key=lambda v: (v["rho_failing"] or 0.0))
        ],
    )  # fmt: skip
    if met:
        head = (
            f"the criterion was met by {len(met)} of {len(verdicts)} candidates ({', '.join(met)})"
        )
    else:
        best = min(verdicts, key=lambda v: v["rho_failing"] or 0.0)
        head = (
            f"no candidate met the criterion; the closest on the failing checkpoints is "
            f"{best['candidate']} (rho {fmt(best['rho_failing'])} where some start fails, "
            f"{fmt(best['rho_all'])} over all)"
        )
    verdict = (
        f"{head}. The shipped graded distance `{graded}` has rho {fmt(g['rho_failing'])} where "
        f"some start fails and {fmt(g['rho_all'])} over all checkpoints (the paper's DTW: "
        f"{fmt(d['rho_failing'])} and {fmt(d['rho_all'])}), final error on "
        f"{g['reference_layout']} {g['final_error_reference']:.3f} against DTW's "
        f"{d['final_error_reference']:.3f}, and aliases {g['final_aliased_share']:.3f} of the "
        f"final pairs against DTW's {d['final_aliased_share']:.3f}."
    )
    budget = _budget(config)
    finals = _finals(scored)
    quality = markdown_table(
        ["algorithm", "checkpoints", "where some start fails", "final optimality",
         "final coverage"],
        [
            [a.upper(), sum(r["algo"] == a for r in scored),
             sum(r["algo"] == a and r["coverage"] < 1 for r in scored),
             mean_sd([r["optimality"] for r in finals if r["algo"] == a]),
             mean_sd([r["coverage"] for r in finals if r["algo"] == a])]
            for a in ALGOS
        ],
    )  # fmt: skip
    notes = [
        f"Criterion: {CRITERION}",
        f"Layouts: {', '.join(layouts)}; {budget['n_starts']} starts per layout (drawn once, "
        "the same for every algorithm, seed and candidate); trajectories capped at the env's "
        "100 steps. LSPI: `lspi.yml` with "
        f"{budget['lspi_samples']} samples, a checkpoint per policy iteration. DQN, PPO, A2C: "
        f"their `GridWorld-v0` entries with {budget['n_timesteps']} timesteps (cut to fit the "
        f"budget), {budget['n_checkpoints']} evenly spaced checkpoints plus the first and the "
        "final policy. Checkpoints are collected once and cached (`cache/`); every candidate "
        "is scored on the same trajectories.",
        "Candidates: every entry of `embedding.distances.DISTANCES`; `-cut` cuts a trajectory "
        "that did not reach the goal after its first full cycle (a deterministic policy that "
        "has not arrived repeats a cycle until the cap). `docs/measures.md` defines each one.",
    ]
    return Summary(
        title="Measures: which trajectory distance grades policies (GridWorld-v0)",
        claim=CLAIM,
        verdict=verdict,
        tables=[table, quality],
        figures=["measures.png"],
        notes=notes,
    )
