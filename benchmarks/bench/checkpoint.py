"""``smembed bench checkpoint``: a checkpoint's stages beside their limits; its share of training.

Three tables, each measured in the same run as what it is compared with:

1. **Stages of one checkpoint** on each env at its default evaluation starts, for an untrained
   PPO ``MlpPolicy`` (seed 0: every trajectory runs to the step cap, the most work a checkpoint
   does). Ours is each stage as the library runs it (median of ``repeats`` after a warm-up);
   the **limit** is what the stage's work costs at the speed of its own kernel, measured alone:

   - rollout: env steps / the env's ``step_batch`` steps/s (one call on the whole batch of
     starts, random actions) **plus** the policy's own ``predict`` calls, replayed on the same
     observations at the same batch sizes (the network is the user's; it has to run);
   - DTW (the paper's distance) and ERP-cut (the graded one): cells (``sum_{i<j} len_i len_j``
     over the sequences each one compares) / the kernel's cells/s on 300 random sequences of
     10..100 steps;
   - MDS: ``scipy.linalg.eigh`` of the double-centred matrix (all eigenpairs; the faster of
     one BLAS thread and the library's default), once per MDS the checkpoint runs (the
     paper's, the graded error's, the reached starts' when some failed);
   - Procrustes: ``scipy.spatial.procrustes`` on the same points, as often;
   - report (policy quality, aliased share, the report's fields), CSV, TensorBoard: no kernel,
     so their limit is 0 and all their time counts against us.

   The whole checkpoint is ``SensorimotorEmbeddingCallback.checkpoint()`` without figures
   (measurement and every writer but the figures); its limit is the sum. Target (declared
   before any run): within 2x on both envs. The figures are timed apart: drawing them in line
   (:func:`embedding.figure_worker.draw_checkpoint`) and what the training path pays with the
   background worker (handing the job over).

2. **The callback's share of training**: PPO (SB3 defaults, ``MlpPolicy``, one env, seed 0)
   for ``timesteps`` on each env, without and with the callback at its defaults, in
   ``share_repeats`` interleaved rounds (medians)
   (``eval_freq=None``: 10 checkpoints over the run, plus the first and the final; figures in
   the background every 5th checkpoint). Overhead = with / without - 1. Target: <= 10%.
   Beside it, the measurement's time of the first checkpoint and the median of the later ones
   (the kernels are loaded already: the breakdown ran first in this process; a fresh process
   pays numba's one-off load at its first checkpoint, ``bench cold``), and the in-run share:
   the callback's own time over the rest of the same run, which does not move when the
   machine's speed drifts between the runs with and without (seen: PPO alone 18-45 s).

3. **Figures off the training path**: ``smembed train`` (its defaults: LSPI on GridWorld-v0)
   wall time, whole process, with figures and with ``--no-figures``, and whether every figure
   file was written. Target: with figures <= 1.25x without.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.timing import median_time

#: Targets, declared before any run.
TARGET_CHECKPOINT_RATIO = 2.0
TARGET_TRAINING_OVERHEAD = 0.10
TARGET_FIGURES_RATIO = 1.25


@dataclass
class Config:
    """Settings of the checkpoint benchmark."""

    #: envs whose checkpoint is broken down (default starts)
    envs: list[str] = field(default_factory=lambda: ["GridWorld-v0", "RovingEye-v0"])
    #: timed repeats per stage (the median is reported), after one warm-up
    repeats: int = 5
    #: PPO training budget per env for the share of training (0: skip)
    timesteps: int = 20_000
    #: rounds of PPO without and with the callback (the medians are compared)
    share_repeats: int = 4  # two rounds' medians moved 2-21 % with the machine's drift
    #: runs of ``smembed train`` with and without figures (0: skip), interleaved
    train_repeats: int = 3
    #: seed of the policy, the starts and the random data
    seed: int = 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    d = Config()
    parser.add_argument("--envs", nargs="+", default=d.envs, help="envs to break down")
    parser.add_argument("--repeats", type=int, default=d.repeats, help="timed repeats (median)")
    parser.add_argument(
        "--timesteps", type=int, default=d.timesteps, help="PPO budget per env (0: skip)"
    )
    parser.add_argument(
        "--share-repeats", type=int, default=d.share_repeats, help="PPO rounds without/with"
    )
    parser.add_argument(
        "--train-repeats", type=int, default=d.train_repeats, help="smembed train runs (0: skip)"
    )
    parser.add_argument("--seed", type=int, default=d.seed, help="seed")


def _cells(seqs: list[Any]) -> float:
    lengths = np.array([len(s) for s in seqs], dtype=np.float64)
    return float((lengths.sum() ** 2 - (lengths**2).sum()) / 2)


def _kernel_speeds(seed: int, repeats: int) -> dict[str, float]:
    """Cells/s of the DTW and ERP kernels on 300 random 2-D sequences of 10..100 steps."""
    from smembed.embedding.dtw import pairwise_dtw
    from smembed.embedding.edit_distances import pairwise_erp

    rng = np.random.default_rng(seed)
    seqs = [rng.standard_normal((int(m), 2)) for m in rng.integers(10, 101, size=300)]
    cells = _cells(seqs)
    return {
        "dtw": cells / median_time(lambda: pairwise_dtw(seqs), repeats),
        "erp": cells / median_time(lambda: pairwise_erp(seqs), repeats),
    }


def _policy_and_env(env_id: str, seed: int) -> tuple[Any, Any, Any]:
    import gymnasium as gym
    from stable_baselines3 import PPO

    from smembed import envs  # noqa: F401  (registers the ids)
    from smembed.embedding.protocol import draw_starts

    env = gym.make(env_id)
    model = PPO("MlpPolicy", env, seed=seed, device="cpu")
    return model, env, draw_starts(env, None, seed)


def _rollout_limit(model: Any, env: Any, trajs: Any, repeats: int) -> dict[str, float]:
    """Return the env's share (steps / steps/s) and the policy's (predicts replayed), seconds."""
    from smembed.embedding._threads import torch_threads
    from smembed.embedding.protocol import check_sensorimotor_env
    from smembed.embedding.rollouts import ROLLOUT_TORCH_THREADS

    base = check_sensorimotor_env(env)
    starts = trajs.starts
    obs, poses, _ = base.reset_batch(starts)
    poses = np.asarray(poses, dtype=np.float64).reshape(len(starts), -1)
    space = env.action_space
    space.seed(0)
    actions = np.array([space.sample() for _ in range(len(starts))])
    elapsed = np.zeros(len(starts), dtype=np.int64)
    per_call = median_time(lambda: base.step_batch(poses, actions, elapsed), repeats)
    steps_per_s = len(starts) / per_call
    lengths = trajs.lengths[:, 0]
    env_steps = int(lengths.sum())
    # The batch of step t holds the trajectories still running: those longer than t.
    sizes = [int((lengths > t).sum()) for t in range(int(lengths.max()))]
    observations = np.asarray(obs)

    def replay() -> None:
        with torch_threads(ROLLOUT_TORCH_THREADS):
            for k in sizes:
                model.predict(observations[:k], deterministic=True)

    policy_s = median_time(replay, repeats)
    return {
        "env_steps": env_steps,
        "steps_per_s": steps_per_s,
        "env_s": env_steps / steps_per_s,
        "policy_s": policy_s,
        "predict_calls": len(sizes),
    }


def _mds_limit(d: Any, repeats: int) -> float:
    import scipy.linalg

    from smembed.embedding._threads import one_blas_thread

    n = d.shape[0]
    j = np.eye(n) - 1.0 / n
    b = -0.5 * j @ (d**2) @ j
    with one_blas_thread(n):  # the faster of one thread and the library's default
        serial = median_time(lambda: scipy.linalg.eigh(b), repeats)
    return min(serial, median_time(lambda: scipy.linalg.eigh(b), repeats))


def breakdown(env_id: str, config: Config, speeds: dict[str, float]) -> dict[str, Any]:
    """Ours and the limit per stage of one checkpoint on ``env_id`` (module docstring, table 1)."""
    from smembed.embedding.rollouts import rollout

    model, env, starts = _policy_and_env(env_id, config.seed)
    trajs = rollout(model, env, starts, seed=config.seed)
    ours, limit, rl = _stages(model, env, starts, trajs, speeds, config)
    whole, inline, handover = _outputs(model, env, starts, config, ours, limit)
    return {
        "env": env_id,
        "n_starts": len(starts),
        "mean_length": float(trajs.lengths.mean()),
        "ours": ours,
        "limit": limit,
        "rollout_limit": rl,
        "whole": whole,
        "whole_limit": sum(limit.values()),
        "figures_inline": inline,
        "figures_handover": handover,
    }


def _stages(
    model: Any, env: Any, starts: Any, trajs: Any, speeds: dict[str, float], config: Config
) -> tuple[dict[str, float], dict[str, float], dict[str, float]]:
    """Each stage of :func:`embedding.evaluate` timed alone, and its limit."""
    from scipy.spatial import procrustes as scipy_procrustes

    from smembed.embedding.distances import DISTANCES, trajectory_distances
    from smembed.embedding.mds import ClassicalMDS
    from smembed.embedding.pipeline import evaluate
    from smembed.embedding.procrustes import procrustes
    from smembed.embedding.rollouts import rollout

    r = config.repeats
    seqs = trajs.sequences(0)
    reached = np.asarray(trajs.reached[:, 0], dtype=bool)
    d = trajectory_distances(seqs, "dtw")
    n_mds = 2 + int(0 < reached.sum() < len(reached))  # paper's, graded, reached subset
    emb = ClassicalMDS(2).fit(d).embedding_
    ours = {
        "rollout": median_time(lambda: rollout(model, env, starts, seed=config.seed), r),
        "DTW (paper's)": median_time(lambda: trajectory_distances(seqs, "dtw"), r),
        "ERP-cut (graded)": median_time(lambda: DISTANCES["erp-cut"](seqs, reached), r),
        "MDS": n_mds * median_time(lambda: ClassicalMDS(2).fit(d), r),
        "Procrustes": n_mds * median_time(lambda: procrustes(starts, emb), r),
    }
    rl = _rollout_limit(model, env, trajs, r)
    limit = {
        "rollout": rl["env_s"] + rl["policy_s"],
        "DTW (paper's)": _cells(seqs) / speeds["dtw"],
        "ERP-cut (graded)": _cells(_cut_sequences(seqs, reached)) / speeds["erp"],
        "MDS": n_mds * _mds_limit(d, r),
        "Procrustes": n_mds * median_time(lambda: scipy_procrustes(starts, emb), r),
    }
    full = median_time(lambda: evaluate(model, env, starts, seed=config.seed), r)
    ours["report (the rest of evaluate)"] = max(0.0, full - sum(ours.values()))
    limit["report (the rest of evaluate)"] = 0.0
    return ours, limit, rl


def _outputs(
    model: Any,
    env: Any,
    starts: Any,
    config: Config,
    ours: dict[str, float],
    limit: dict[str, float],
) -> tuple[float, float, float]:
    """Time the writers (into ``ours``), the whole checkpoint and the figures both ways."""
    from stable_baselines3.common.logger import configure

    from smembed.embedding.callback import SensorimotorEmbeddingCallback, checkpoint_row
    from smembed.embedding.figure_worker import FigureJob, draw_checkpoint
    from smembed.embedding.pipeline import evaluate
    from smembed.embedding.writers import Checkpoint, CsvWriter, FigureWriter, TensorBoardWriter

    r = config.repeats
    with tempfile.TemporaryDirectory() as folder:
        logger = configure(folder, ["tensorboard", "csv"])
        report = evaluate(model, env, starts, seed=config.seed)
        row = checkpoint_row(report, 0, 0, 0.1, list(report.warnings))
        cp = Checkpoint(row, report, list(report.warnings), [row])
        csv_writer = CsvWriter(Path(folder) / "embedding.csv")
        tb = TensorBoardWriter(logger=logger)
        ours["CSV row"] = median_time(lambda: csv_writer.write(cp), r)
        ours["TensorBoard"] = median_time(lambda: tb.write(cp), r)
        limit["CSV row"] = limit["TensorBoard"] = 0.0
        cb = SensorimotorEmbeddingCallback(env, log_figures=False, seed=config.seed)
        cb.init_callback(_Model(model, logger))
        whole = median_time(lambda: _fresh_checkpoint(cb), r)
        job = FigureJob(
            0, report.poses, report.aligned_points, report.weights, report.method,
            report.procrustes_error, [0], [report.procrustes_error], [0.0], "quality", folder,
        )  # fmt: skip
        inline = median_time(lambda: draw_checkpoint(job), r)
        writer = FigureWriter(folder, 1, background=True, logger=logger)
        writer._draw(cp)  # starts the worker (not timed: once per run)
        handover = median_time(lambda: writer._draw(cp), r)
        writer.close()
    return whole, inline, handover


def _cut_sequences(seqs: list[Any], reached: Any) -> list[Any]:
    from smembed.embedding.edit_distances import cycle_cut_lengths

    out = list(seqs)
    todo = [i for i, s in enumerate(seqs) if not reached[i] and len(s) >= 3]
    if todo:
        for i, k in zip(todo, cycle_cut_lengths([seqs[i][:-1] for i in todo]), strict=True):
            out[i] = np.vstack([seqs[i][: int(k)], seqs[i][-1:]])
    return out


def _fresh_checkpoint(cb: Any) -> None:
    cb._last_step = None  # measure again at the same step
    cb.checkpoint()


class _Model:
    """What the callback needs of a model: the policy, a logger, the step count."""

    num_timesteps = 0

    def __init__(self, model: Any, logger: Any) -> None:
        self._model, self.logger, self.policy = model, logger, model.policy

    def predict(self, *args: Any, **kwargs: Any) -> Any:
        return self._model.predict(*args, **kwargs)

    def get_env(self) -> None:
        return None


def training_share(env_id: str, config: Config) -> dict[str, float]:
    """PPO for ``config.timesteps`` on ``env_id`` without and with the callback (table 2).

    ``config.share_repeats`` rounds, each without then with; the medians are compared.
    """
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    from smembed import envs  # noqa: F401
    from smembed.embedding.callback import SensorimotorEmbeddingCallback

    torch.set_num_threads(1)  # as smembed train does (--num-threads 1)
    runs: dict[str, list[float]] = {"without": [], "with": []}
    in_run: list[float] = []
    out: dict[str, float] = {}
    for _ in range(config.share_repeats):
        for name in runs:
            with tempfile.TemporaryDirectory() as folder:
                model = PPO("MlpPolicy", gym.make(env_id), seed=config.seed, device="cpu")
                cb = None
                if name == "with":
                    cb = SensorimotorEmbeddingCallback(seed=config.seed, log_path=folder)
                t0 = time.perf_counter()
                model.learn(config.timesteps, callback=cb)
                runs[name].append(time.perf_counter() - t0)
                if cb is not None:
                    times = [row["eval_time"] for row in cb.history]
                    out["checkpoints"] = len(times)
                    out["embedding_s"] = cb.total_time
                    out["first_s"], out["later_s"] = times[0], statistics.median(times[1:])
                    in_run.append(cb.total_time / (runs["with"][-1] - cb.total_time))
    out.update({name: statistics.median(times) for name, times in runs.items()})
    out["overhead"] = out["with"] / out["without"] - 1
    out["in_run"] = statistics.median(in_run)
    return out


def figures_share(config: Config) -> dict[str, Any]:
    """``smembed train`` whole-process wall time with and without figures (table 3)."""
    runs: dict[str, list[float]] = {"figures": [], "no figures": []}
    complete = True
    for _ in range(config.train_repeats):
        for name in runs:
            with tempfile.TemporaryDirectory() as logs:
                args = [sys.executable, "-m", "smembed.benchmarks", "train", "-f", logs, "-tb", ""]
                if name == "no figures":
                    args.append("--no-figures")
                t0 = time.perf_counter()
                out = subprocess.run(args, capture_output=True, text=True, check=False)
                runs[name].append(time.perf_counter() - t0)
                if out.returncode != 0:
                    raise RuntimeError(f"smembed train failed:\n{out.stderr[-2000:]}")
                if name == "figures":
                    run_dir = next(Path(logs).rglob("embedding.csv")).parent
                    names = {p.name for p in (run_dir / "figures").glob("*.png")}
                    complete &= {"embedding.png", "scree.png", "error_vs_quality.png"} <= names
    med = {k: statistics.median(v) for k, v in runs.items()}
    return {**med, "ratio": med["figures"] / med["no figures"], "complete": complete}


def main(config: Config) -> dict[str, Any]:
    """Run the three measurements (module docstring)."""
    if config.repeats < 1:
        raise ValueError(f"repeats must be >= 1; got {config.repeats}.")
    speeds = _kernel_speeds(config.seed, config.repeats)
    out: dict[str, Any] = {"speeds": speeds, "breakdown": [], "training": {}}
    for env_id in config.envs:
        out["breakdown"].append(breakdown(env_id, config, speeds))
    if config.timesteps > 0:
        for env_id in config.envs:
            out["training"][env_id] = training_share(env_id, config)
    if config.train_repeats > 0:
        out["figures"] = figures_share(config)
    return out


def _ms(s: float) -> str:
    return f"{1e3 * s:.1f}"


def _ratio(a: float, b: float) -> str:
    return f"{a / b:.2f}" if b > 0 else "-"


def print_result(config: Config, result: dict[str, Any]) -> None:
    """Print :func:`main`'s result: the three tables and the verdicts."""
    from smembed.benchmarks.common.machine import machine
    from smembed.benchmarks.common.tables import markdown_table

    sp = result["speeds"]
    print(
        f"machine: {machine()}; median of {config.repeats} after a warm-up; kernels alone: DTW "
        f"{sp['dtw'] / 1e9:.2f} Gcells/s, ERP {sp['erp'] / 1e9:.2f} Gcells/s"
    )
    for b in result["breakdown"]:
        rl = b["rollout_limit"]
        print(
            f"\n{b['env']}: one checkpoint of an untrained PPO MlpPolicy, {b['n_starts']} default "
            f"starts, mean length {b['mean_length']:.1f}; rollout limit = {rl['env_steps']:,} env "
            f"steps at {rl['steps_per_s']:,.0f} steps/s ({_ms(rl['env_s'])} ms) + the policy's "
            f"{rl['predict_calls']} predict calls replayed ({_ms(rl['policy_s'])} ms)"
        )
        rows = [
            [stage, _ms(t), _ms(b["limit"][stage]), _ratio(t, b["limit"][stage])]
            for stage, t in b["ours"].items()
        ]
        whole, lim = b["whole"], b["whole_limit"]
        rows.append(["**whole checkpoint, no figures**", _ms(whole), _ms(lim), _ratio(whole, lim)])
        rows.append(["figures drawn in line (3 PNG + pixels)", _ms(b["figures_inline"]), "-", "-"])
        rows.append(["figures: training path (background)", _ms(b["figures_handover"]), "-", "-"])
        print(markdown_table(["stage", "ours ms", "limit ms", "ratio"], rows, align=True))
        ok = "yes" if whole <= TARGET_CHECKPOINT_RATIO * lim else "NO"
        print(f"whole checkpoint within {TARGET_CHECKPOINT_RATIO:g}x its limit: {ok}")
    if result["training"]:
        print(
            f"\nPPO (SB3 defaults, MlpPolicy, 1 env, 1 torch thread) for {config.timesteps:,} "
            "timesteps, without and with SensorimotorEmbeddingCallback at its defaults "
            "(eval_freq=None: 10 checkpoints + first + final; figures every 5th, background); "
            f"median of {config.share_repeats} rounds. Overhead: with / without - 1 (the target). "
            "In-run share: the callback's own time over the rest of the same run, which a "
            "machine whose speed drifts between runs does not move"
        )
        rows = []
        for env_id, t in result["training"].items():
            rows.append(
                [env_id, f"{t['without']:.1f}", f"{t['with']:.1f}", int(t["checkpoints"]),
                 f"{t['embedding_s']:.2f}", f"{t['first_s']:.2f}", f"{t['later_s']:.3f}",
                 f"{100 * t['in_run']:.1f}%", f"{100 * t['overhead']:.1f}%",
                 "yes" if t["overhead"] <= TARGET_TRAINING_OVERHEAD else "NO"]
            )  # fmt: skip
        header = ["env", "without s", "with s", "checkpoints", "embedding s", "first s"]
        header += ["each later s", "in-run share", "overhead"]
        header.append(f"overhead <= {100 * TARGET_TRAINING_OVERHEAD:.0f}%")
        print(markdown_table(header, rows, align=True))
    if "figures" in result:
        f = result["figures"]
        ok = "yes" if f["ratio"] <= TARGET_FIGURES_RATIO and f["complete"] else "NO"
        print(
            f"\nsmembed train (LSPI, GridWorld-v0, its defaults), whole process, median of "
            f"{config.train_repeats}: with figures {f['figures']:.2f} s, --no-figures "
            f"{f['no figures']:.2f} s, ratio {f['ratio']:.2f}; every figure written: "
            f"{'yes' if f['complete'] else 'NO'}; within {TARGET_FIGURES_RATIO}x: {ok}"
        )


def run(args: argparse.Namespace) -> int:
    """Run :func:`main` on the flags and print the tables."""
    config = Config(
        envs=args.envs,
        repeats=args.repeats,
        timesteps=args.timesteps,
        share_repeats=args.share_repeats,
        train_repeats=args.train_repeats,
        seed=args.seed,
    )
    print_result(config, main(config))
    return 0
