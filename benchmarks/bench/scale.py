"""``smembed bench scale``: landmark MDS end to end at 100,000 starts, beside the full method.

Three cases, each in a fresh child process (so that its peak memory is its own; numba kernels
come from the on-disk cache and are warmed up before the clock starts):

- **eye**: RovingEye on a generated smooth image (:func:`smooth_image`: one wide Gaussian hill
  plus blurred noise, seeded) whose largest region of attraction holds at least ``eye_n`` start
  pixels, the gradient policy (:class:`agents.GradientPolicy`), ``eye_n`` evaluation starts;
- **grid**: GridWorld on an open ``grid_side`` x ``grid_side`` layout with the goal in a corner
  (every free cell a start, paths up to ``2 (side - 1)`` steps), the shortest-path policy (an
  oracle reading the env's distance table, named so);
- **accuracy**: the eye case at ``accuracy_n`` starts: the full method's Procrustes error beside
  landmark MDS's at each ``L`` of ``landmarks`` on the same trajectories;
- **worlds**: worlds made up for this benchmark, on which no test asserts an accuracy and no
  experiment runs
  (:data:`WORLDS`: GridWorld layouts of 36-58 cells a side, open and with walls, under the
  fixed-order shortest-path policy, and a RovingEye image of two hills and a ripple under the
  gradient policy): the full method's error beside landmark MDS at its defaults (``L`` = 200 per
  draw, three draws pooled) for ``world_seeds`` seeds of the landmark draw, the spread the
  report carries (``landmark_spread``), and the unweighted one-draw landmark MDS it replaced.

Stages timed (``time.perf_counter``, one run each: at these sizes a run takes seconds to
minutes): ``env`` (building the env and its scene), ``starts`` (``evaluation_starts``),
``rollout``, ``distances``, ``embedding``, ``procrustes``; peak memory is the child's maximum
resident set size (``resource.getrusage``). The full all-pairs method runs beside the landmark
one where its predicted time (from the landmark run's DTW rate) fits in ``full_limit_s`` and its
matrix in memory; otherwise the line says why not.

The worlds and the grid's oracle are built in :mod:`benchmarks.bench._scale_worlds`; this module
runs the cases, times them and prints the tables.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import resource
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from smembed.benchmarks.bench._scale_worlds import (
    WORLDS,
    ShortestPathPolicy,
    open_layout,
    smooth_image,
    world_trajectories,
)
from smembed.benchmarks.common.machine import machine

#: The issue's targets (declared before any run): seconds end to end, GiB peak, and the accuracy
#: gap at n = 2,000.
TARGETS = {"eye_s": 120.0, "eye_gib": 4.0, "grid_s": 60.0, "accuracy_gap": 0.02}


@dataclass
class Config:
    """Settings of the scale benchmark."""

    #: RovingEye starts
    eye_n: int = 100_000
    #: side of the generated square image (its largest region must hold eye_n start pixels)
    image_side: int = 420
    #: GridWorld open layout side (side**2 - 1 starts)
    grid_side: int = 100
    #: starts of the accuracy case
    accuracy_n: int = 2000
    #: numbers of landmarks compared in the accuracy case
    landmarks: list[int] = field(default_factory=lambda: [50, 100, 200, 400])
    #: landmarks of the eye and grid cases (None: the default, DEFAULT_N_LANDMARKS)
    n_landmarks: int | None = None
    #: run the full method beside landmark MDS when predicted to take at most this long
    full_limit_s: float = 120.0
    #: seed of the image, the starts and the landmark choice
    seed: int = 0
    #: which cases to run
    cases: list[str] = field(default_factory=lambda: ["eye", "grid", "accuracy", "worlds"])
    #: worlds of the worlds case (names in WORLDS)
    worlds: list[str] = field(default_factory=lambda: list(WORLDS))
    #: seeds of the landmark draw per world
    world_seeds: int = 3
    #: shrink every GridWorld world to at most this many cells a side (None: their own size)
    world_side: int | None = None


CASES = ("eye", "grid", "accuracy", "worlds")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    d = Config()
    parser.add_argument("--eye-n", type=int, default=d.eye_n, help="RovingEye starts")
    parser.add_argument("--image-side", type=int, default=d.image_side, help="image side")
    parser.add_argument("--grid-side", type=int, default=d.grid_side, help="GridWorld side")
    parser.add_argument("--accuracy-n", type=int, default=d.accuracy_n, help="accuracy starts")
    parser.add_argument("--landmarks", type=int, nargs="+", default=d.landmarks, help="L values")
    parser.add_argument("--n-landmarks", type=int, default=None, help="L of the eye/grid cases")
    parser.add_argument("--full-limit-s", type=float, default=d.full_limit_s, help="full budget")
    parser.add_argument("--seed", type=int, default=d.seed, help="seed")
    parser.add_argument("--cases", nargs="+", choices=CASES, default=d.cases, help="cases")
    parser.add_argument("--worlds", nargs="+", choices=list(WORLDS), default=d.worlds,
                        help="worlds of the worlds case")  # fmt: skip
    parser.add_argument("--world-seeds", type=int, default=d.world_seeds, help="draw seeds")


def _peak_gib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB on Linux


def _warm_up() -> None:
    from smembed.embedding.dtw import cdist_dtw, pairwise_dtw

    rng = np.random.default_rng(0)
    seqs = [rng.standard_normal((40, 2)) for _ in range(96)]
    pairwise_dtw(seqs)
    cdist_dtw(seqs * 40, seqs[:8])


def _timed(stages: dict[str, float], name: str, fn: Callable[[], Any]) -> Any:
    t0 = time.perf_counter()
    out = fn()
    stages[name] = time.perf_counter() - t0
    return out


def _embed(
    seqs: list[npt.NDArray[np.float64]],
    poses: npt.NDArray[np.float64],
    n_landmarks: int | None,
    seed: int,
    full_limit_s: float,
) -> dict[str, Any]:
    """Landmark stages, then the full method where it fits; times and errors."""
    from smembed.embedding.pipeline import embed_sequences

    timings: dict[str, float] = {}
    report = embed_sequences(
        seqs, poses, method="bench", n_landmarks=n_landmarks, seed=seed, timings=timings
    )
    lmds = report.landmark_mds
    assert lmds is not None
    big_l = len(lmds.landmark_indices_)
    out: dict[str, Any] = {
        "landmark": {
            **timings,
            "error": report.procrustes_error,
            "L": len(lmds.draw_landmarks_[0]),
            "all_L": big_l,
            "draws": len(lmds.draw_landmarks_),
            "spread": report.landmark_spread,
        }
    }
    n = len(seqs)
    predicted = timings["distances"] * n / (2 * big_l)
    gib = 3 * n * n * 8 / 2**30  # the matrix, its square and the centred copy
    if predicted > full_limit_s or gib > 4:
        out["full"] = {"skipped": f"predicted {predicted:.0f} s, {gib:.1f} GiB"}
        return out
    out["full"] = _full(seqs, poses)
    return out


def _full(seqs: list[npt.NDArray[np.float64]], poses: npt.NDArray[np.float64]) -> dict[str, Any]:
    """Run the paper's method (all-pairs DTW, classical MDS, Procrustes): times, error."""
    from smembed.embedding.dtw import pairwise_dtw
    from smembed.embedding.pipeline import embed_distances

    full: dict[str, float] = {}
    d = _timed(full, "distances", lambda: pairwise_dtw(seqs))
    rep = embed_distances(d, poses, method="bench", timings=full)
    return {**full, "error": rep.procrustes_error}


def run_eye(config: Config) -> dict[str, Any]:
    """Run the RovingEye case, end to end."""
    from smembed.agents.scripted import GradientPolicy
    from smembed.embedding import rollout
    from smembed.embedding.protocol import draw_starts
    from smembed.envs.roving_eye import RovingEyeEnv

    _warm_up()
    stages: dict[str, float] = {}
    t0 = time.perf_counter()
    image = smooth_image(config.image_side, config.seed)
    env = _timed(stages, "env", lambda: RovingEyeEnv(image=image))
    starts = _timed(stages, "starts", lambda: draw_starts(env, config.eye_n, config.seed))
    policy = GradientPolicy(env)
    trajs = _timed(stages, "rollout", lambda: rollout(policy, env, starts, seed=config.seed))
    seqs = trajs.sequences()
    out = _embed(seqs, trajs.starts, config.n_landmarks, config.seed, config.full_limit_s)
    out["stages"] = stages
    out["total_s"] = time.perf_counter() - t0
    out["n"] = len(seqs)
    out["region"] = int(env.region_sizes[0])
    out["mean_length"] = float(trajs.lengths.mean())
    out["reached"] = float(trajs.reached.mean())
    out["peak_gib"] = _peak_gib()
    return out


def run_grid(config: Config) -> dict[str, Any]:
    """Run the GridWorld case, end to end."""
    import gymnasium as gym

    from smembed import envs  # noqa: F401  (registers GridWorld-v0)
    from smembed.embedding import rollout

    _warm_up()
    stages: dict[str, float] = {}
    t0 = time.perf_counter()
    side = config.grid_side
    env = _timed(
        stages,
        "env",
        lambda: gym.make("GridWorld-v0", layout=open_layout(side), max_episode_steps=2 * side),
    )
    starts = _timed(stages, "starts", lambda: env.unwrapped.evaluation_starts())
    policy = ShortestPathPolicy(env)
    trajs = _timed(stages, "rollout", lambda: rollout(policy, env, starts, seed=config.seed))
    seqs = trajs.sequences()
    out = _embed(seqs, trajs.starts, config.n_landmarks, config.seed, config.full_limit_s)
    out.update(stages=stages, total_s=time.perf_counter() - t0, n=len(seqs))
    out.update(mean_length=float(trajs.lengths.mean()), reached=float(trajs.reached.mean()))
    out["peak_gib"] = _peak_gib()
    return out


def run_accuracy(config: Config) -> dict[str, Any]:
    """Full method and landmark MDS at several ``L`` on the same ``accuracy_n`` trajectories."""
    from smembed.agents.scripted import GradientPolicy
    from smembed.embedding import rollout
    from smembed.embedding.landmark import DEFAULT_N_LANDMARKS
    from smembed.embedding.pipeline import embed_sequences
    from smembed.embedding.protocol import draw_starts
    from smembed.envs.roving_eye import RovingEyeEnv

    _warm_up()
    env = RovingEyeEnv(image=smooth_image(config.image_side, config.seed))
    starts = draw_starts(env, config.accuracy_n, config.seed)
    trajs = rollout(GradientPolicy(env), env, starts, seed=config.seed)
    seqs = trajs.sequences()
    full = _full(seqs, trajs.starts)
    rows = []
    for big_l in sorted({*config.landmarks, DEFAULT_N_LANDMARKS}):
        if big_l > len(seqs):
            continue
        timings: dict[str, float] = {}
        rep = embed_sequences(
            seqs,
            trajs.starts,
            method="bench",
            n_landmarks=big_l,
            seed=config.seed,
            timings=timings,
        )
        lmds = rep.landmark_mds
        assert lmds is not None
        all_l = len(lmds.landmark_indices_)
        rows.append(
            {"L": big_l, "all_L": all_l, "error": rep.procrustes_error,
             "spread": rep.landmark_spread, **timings}
        )  # fmt: skip
    return {"full": full, "rows": rows, "n": len(seqs), "default_L": DEFAULT_N_LANDMARKS}


def run_worlds(config: Config) -> dict[str, Any]:
    """Full method beside landmark MDS (defaults, and unweighted one-draw) on each world."""
    from smembed.embedding import procrustes
    from smembed.embedding.dtw import pairwise_dtw
    from smembed.embedding.landmark import DEFAULT_N_LANDMARKS, LandmarkMDS
    from smembed.embedding.mds import ClassicalMDS
    from smembed.embedding.pipeline import embed_sequences

    _warm_up()
    out = []
    for name in config.worlds:
        trajs = world_trajectories(name, config.world_side, config.accuracy_n, config.seed)
        seqs, poses = trajs.sequences(), trajs.starts
        n = len(seqs)
        t0 = time.perf_counter()
        full = ClassicalMDS(2, n_spectrum=3).fit(pairwise_dtw(seqs))
        full_s = time.perf_counter() - t0
        full_error = float(procrustes(poses, full.embedding_).error)
        draws = []
        for seed in range(config.world_seeds):
            t0 = time.perf_counter()
            rep = embed_sequences(seqs, poses, method="bench", seed=seed)
            seconds = time.perf_counter() - t0
            big_l = min(DEFAULT_N_LANDMARKS, n)
            old = LandmarkMDS(n_landmarks=big_l, seed=seed, weighting="uniform").fit(seqs)
            draws.append(
                {
                    "error": rep.procrustes_error,
                    "L": len(rep.landmark_mds.landmark_indices_),  # type: ignore[union-attr]
                    "each": rep.landmark_errors,
                    "spread": rep.landmark_spread,
                    "seconds": seconds,
                    "unweighted": float(procrustes(poses, old.embedding_).error),
                }
            )
        spectrum = full.spectrum_
        out.append(
            {
                "world": name,
                "n": n,
                "reached": float(trajs.reached.mean()),
                "full": full_error,
                "full_s": full_s,
                "gap_23": float(spectrum[1] / spectrum[2]) if spectrum[2] > 0 else float("inf"),
                "draws": draws,
            }
        )
    return {"worlds": out, "seeds": config.world_seeds}


RUNNERS: dict[str, Callable[[Config], dict[str, Any]]] = {
    "eye": run_eye,
    "grid": run_grid,
    "accuracy": run_accuracy,
    "worlds": run_worlds,
}


def _child(case: str, config: dict[str, Any]) -> dict[str, Any]:
    return RUNNERS[case](Config(**config))


def check(config: Config) -> None:
    """Raise ``ValueError`` naming the sizes of ``config`` that cannot run."""
    unknown = [w for w in config.worlds if w not in WORLDS]
    if unknown or config.world_seeds < 1:
        raise ValueError(
            f"worlds must be names in {sorted(WORLDS)} and world_seeds >= 1; got "
            f"worlds={config.worlds}, world_seeds={config.world_seeds}."
        )
    if config.eye_n < 10 or config.accuracy_n < 10 or config.grid_side < 3:
        raise ValueError(
            "eye_n and accuracy_n must be >= 10 and grid_side >= 3; got "
            f"eye_n={config.eye_n}, accuracy_n={config.accuracy_n}, grid_side={config.grid_side}."
        )


def main(
    config: Config, on_case: Callable[[str, dict[str, Any]], None] | None = None
) -> dict[str, Any]:
    """Run each case of ``config.cases`` in a fresh child process; return their results.

    ``on_case(name, result)`` is called as each case finishes (``run`` prints it then).
    """
    check(config)
    results: dict[str, Any] = {}
    context = multiprocessing.get_context("spawn")
    for case in config.cases:
        with concurrent.futures.ProcessPoolExecutor(1, mp_context=context) as pool:
            results[case] = pool.submit(_child, case, asdict(config)).result()
        if on_case is not None:
            on_case(case, results[case])
    return results


def _stage_row(
    name: str, r: dict[str, Any], target_s: float, target_gib: float | None = None
) -> list[str]:
    lm, full = r["landmark"], r["full"]
    st = r["stages"]
    emb = lm["mds"]
    row = [name, str(r["n"]), f"{r['mean_length']:.1f}", str(lm["L"])]
    row += [f"{lm['all_L']} ({lm['draws']} draws)"]
    row += [f"{st[k]:.1f}" for k in ("env", "starts", "rollout")]
    row += [f"{lm['distances']:.1f}", f"{emb:.2f}", f"{lm['procrustes']:.2f}"]
    row += [f"{r['total_s']:.1f}", f"{r['peak_gib']:.2f}", f"{lm['error']:.4f}"]
    if "skipped" in full:
        row += [f"does not fit ({full['skipped']})"]
    else:
        row += [
            f"{full['distances']:.1f} s DTW + {full['mds']:.2f} s MDS, error {full['error']:.4f}"
        ]
    ok = r["total_s"] < target_s and (target_gib is None or r["peak_gib"] < target_gib)
    verdict = "yes" if ok else "NO"
    return [*row, verdict]


def _print(results: dict[str, Any]) -> None:
    from smembed.benchmarks.common.tables import markdown_table

    header = ["case", "n", "mean steps", "L", "landmarks", "env", "starts", "rollout"]
    header += ["distances"]
    header += ["embedding", "procrustes", "total", "peak GiB", "landmark error", "full method"]
    header += ["under target"]
    rows = []
    if "eye" in results:
        r = results["eye"]
        print(
            f"eye: generated image, largest region {r['region']} pixels, gradient policy, "
            f"{100 * r['reached']:.1f} % reached the goal"
        )
        rows.append(_stage_row("RovingEye", r, TARGETS["eye_s"], TARGETS["eye_gib"]))
    if "grid" in results:
        rows.append(_stage_row("GridWorld", results["grid"], TARGETS["grid_s"]))
    if rows:
        print(markdown_table(header, rows, align=True))
        print(
            f"targets: RovingEye < {TARGETS['eye_s']:.0f} s and < {TARGETS['eye_gib']:.0f} GiB, "
            f"GridWorld < {TARGETS['grid_s']:.0f} s (end to end: env + starts + rollout + "
            "distances + embedding + procrustes)"
        )
    if "accuracy" in results:
        _print_accuracy(results["accuracy"])
    if "worlds" in results:
        _print_worlds(results["worlds"])


def _print_accuracy(a: dict[str, Any]) -> None:
    from smembed.benchmarks.common.tables import markdown_table

    full = a["full"]
    print(
        f"\naccuracy: RovingEye, {a['n']} starts, the same trajectories; full method "
        f"(all pairs + classical MDS): error {full['error']:.4f} in "
        f"{full['distances'] + full['mds']:.2f} s"
    )
    rows = []
    for r in a["rows"]:
        gap = r["error"] - full["error"]
        mark = " (default)" if r["L"] == a["default_L"] else ""
        ok = "yes" if abs(gap) <= TARGETS["accuracy_gap"] else "NO"
        rows.append(
            [
                f"{r['L']}{mark}",
                str(r["all_L"]),
                f"{r['error']:.4f}",
                "" if r["spread"] is None else f"{r['spread']:.4f}",
                f"{gap:+.4f}",
                f"{r['distances'] + r['mds']:.2f}",
                ok,
            ]
        )
    from smembed.embedding.landmark import DEFAULT_DRAWS

    header = ["L", f"landmarks ({DEFAULT_DRAWS} draws)", "landmark error", "spread"]
    header += ["minus full", "seconds"]
    header += ["within 0.02"]
    print(markdown_table(header, rows, align=True))


def _print_worlds(w: dict[str, Any]) -> None:
    from smembed.benchmarks.common.tables import markdown_table

    gap = TARGETS["accuracy_gap"]
    seeds = w["seeds"]
    print(
        "\nheld-out worlds (made up for this benchmark; no test asserts their accuracy): "
        "landmark MDS at its defaults (L = 200 per draw, 3 draws pooled) against the full "
        f"method, {seeds} seeds of "
        "the landmark draw; 'spread' is the report's landmark_spread (sd of the three draws' "
        "errors, each draw alone); 'unweighted' is the one-draw landmark MDS of before "
        "(de Silva & Tenenbaum, L = 200)"
    )
    header = ["world", "n", "full error", "lambda2/lambda3", "L (seed 0)", "landmark error"]
    header += ["minus full", "spread", f"max abs minus full ({seeds} seeds)", f"within {gap}"]
    header += ["unweighted: max abs minus full"]
    rows, held = [], 0
    for r in w["worlds"]:
        first = r["draws"][0]
        worst = max(abs(d["error"] - r["full"]) for d in r["draws"])
        old = max(abs(d["unweighted"] - r["full"]) for d in r["draws"])
        ok = worst <= gap
        held += ok
        spread = "" if first["spread"] is None else f"{first['spread']:.4f}"
        rows.append(
            [
                r["world"], str(r["n"]), f"{r['full']:.4f}", f"{r['gap_23']:.2f}",
                str(first["L"]), f"{first['error']:.4f}", f"{first['error'] - r['full']:+.4f}",
                spread, f"{worst:.4f}", "yes" if ok else "NO", f"{old:.4f}",
            ]
        )  # fmt: skip
    print(markdown_table(header, rows, align=True))
    print(f"within {gap} at every seed: {held} of {len(rows)} worlds")


def run(args: argparse.Namespace) -> int:
    """Run :func:`main` on the flags and print the tables."""
    from smembed.benchmarks.common.errors import UsageError

    config = Config(
        eye_n=args.eye_n,
        image_side=args.image_side,
        grid_side=args.grid_side,
        accuracy_n=args.accuracy_n,
        landmarks=args.landmarks,
        n_landmarks=args.n_landmarks,
        full_limit_s=args.full_limit_s,
        seed=args.seed,
        cases=args.cases,
        worlds=args.worlds,
        world_seeds=args.world_seeds,
    )
    try:
        check(config)  # before the first line is printed
        print(f"machine: {machine()}; one run per case; seconds")
        main(config, on_case=lambda name, result: _print({name: result}))
    except ValueError as e:
        raise UsageError(str(e)) from e
    return 0
