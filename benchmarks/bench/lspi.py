"""``smembed bench lspi``: LSPI per-iteration time against MushroomRL's LSPI, in the same run.

On open n x n GridWorlds (goal in a corner, 4 actions, gamma 0.9) our :class:`agents.LSPI`
collects uniform samples through the env API (``reset(options={"start": pose})`` + ``step``),
then iterates until the greedy policy stops changing; the benchmark reports the collection time,
the one-off preparation (merging identical transitions, the fixed part of ``A``), the median
time of one policy iteration (LSTDQ solve + greedy step), the number of iterations, and whether
the final greedy policy is optimal (every start's path length equals its BFS distance).

The peer, MushroomRL 1.10's ``LSPI``, is fitted on the very same samples with the same features
(one-hot state x action indicators, no bias; MushroomRL has no ridge term). Its time per
iteration is the median interval between its successive ``set_weights`` calls over
``--peer-repeats`` fits (the first interval of each fit, which includes parsing the dataset, is
left out); ours is the median over the iterations of one run after the first. It builds dense
``n_samples x n_features`` arrays, so sizes whose estimated footprint exceeds ``--peer-max-gib``
are skipped and the output says so. MushroomRL pins an old torch, so it is not a project
dependency: ``pip install --no-deps mushroom-rl==1.10.2 pygame`` puts it beside ours.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smembed.benchmarks.common.tables import markdown_table

PEER_INSTALL = "pip install --no-deps mushroom-rl==1.10.2 pygame"


@dataclass
class Config:
    """Benchmark settings.

    Attributes
    ----------
    sizes : list of int
        Side lengths of the open grids.
    samples : list of int
        Samples per size (same length as ``sizes``); default 50k for n <= 10, else 200k.
    seed : int
        Seed of LSPI (hence of the samples).
    peer : bool
        Run MushroomRL beside ours.
    peer_max_gib : float
        Skip the peer where its dense arrays would exceed this many GiB.
    peer_repeats : int
        Fits of the peer per size; its time per iteration is the median over all of them.
    logdir : str or None
        TensorBoard directory: each size's run is logged there as ``open{n}x{n}_1``.
    figure : str or None
        PNG of ``train/policy_changes`` and ``train/relative_weight_change`` against the policy
        iteration, read back from the TensorBoard event files (needs ``logdir``).
    """

    sizes: list[int] = field(default_factory=lambda: [10, 40, 80])
    samples: list[int] = field(default_factory=list)
    seed: int = 0
    peer: bool = True
    peer_max_gib: float = 4.0
    peer_repeats: int = 3
    logdir: str | None = None
    figure: str | None = None

    def __post_init__(self) -> None:
        if self.peer_repeats < 1:
            raise ValueError(f"peer_repeats must be >= 1; got {self.peer_repeats}.")
        if self.figure is not None and self.logdir is None:
            raise ValueError("figure needs logdir (the curves are read from TensorBoard).")
        if not self.sizes or any(n < 2 for n in self.sizes):
            raise ValueError(f"sizes must be ints >= 2; got {self.sizes}.")
        if not self.samples:
            self.samples = [50_000 if n <= 10 else 200_000 for n in self.sizes]
        if len(self.samples) != len(self.sizes) or any(s < 1 for s in self.samples):
            raise ValueError(
                f"samples must give one positive count per size; got {self.samples} for sizes "
                f"{self.sizes}."
            )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add this benchmark's flags."""
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 40, 80], help="grid sides")
    parser.add_argument(
        "--samples", type=int, nargs="+", default=[], help="samples per size (default 50k/200k)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of LSPI and its samples")
    parser.add_argument("--no-peer", action="store_true", help="skip MushroomRL")
    parser.add_argument(
        "--peer-max-gib", type=float, default=4.0, help="memory cap for MushroomRL's dense arrays"
    )
    parser.add_argument("--peer-repeats", type=int, default=3, help="MushroomRL fits per size")
    parser.add_argument("--logdir", default=None, help="TensorBoard directory for the runs")
    parser.add_argument(
        "--figure", default=None, help="PNG of the per-iteration TensorBoard curves (with --logdir)"
    )


def open_layout(n: int) -> list[str]:
    """Return an open n x n layout with the goal in the top-left corner."""
    return ["G" + "." * (n - 1)] + ["." * n] * (n - 1)


def peer_gib(n_samples: int, n_states: int, n_actions: int) -> float:
    """Estimated peak of MushroomRL's dense arrays in GiB.

    ``fit`` holds phi(s) and phi(s') (``n x S``), phi(s, a), phi(s', a') and their difference
    (``n x S A``) in float64.
    """
    return n_samples * n_states * (2 + 3 * n_actions) * 8 / 2**30


def ours(n: int, n_samples: int, seed: int, logdir: str | None = None) -> dict[str, Any]:
    """Train our LSPI on an open n x n grid; return timings, the samples and optimality."""
    import gymnasium as gym
    from stable_baselines3.common.callbacks import BaseCallback

    from smembed import envs  # noqa: F401  (registers GridWorld-v0)
    from smembed.agents import LSPI

    class Timings(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.lstdq: list[float] = []
            self.collect = self.prepare = 0.0

        def _on_step(self) -> bool:
            self.lstdq.append(float(self.locals["lstdq_s"]))
            self.collect = float(self.locals["collect_s"])
            self.prepare = float(self.locals["prepare_s"])
            return True

    env = gym.make("GridWorld-v0", layout=open_layout(n))
    model = LSPI("LinearQPolicy", env, max_iterations=500, seed=seed, tensorboard_log=logdir)
    timings = Timings()
    model.learn(n_samples, callback=timings, tb_log_name=f"open{n}x{n}")
    u = env.unwrapped
    starts = u.evaluation_starts()  # type: ignore[attr-defined]
    s = np.array([u.state_of(p) for p in starts])  # type: ignore[attr-defined]
    shortest = u.distance_to_goal[s]  # type: ignore[attr-defined]
    steps = np.zeros(len(s), dtype=np.int64)
    for _ in range(int(shortest.max()) + 1):
        live = s != u.goal_state  # type: ignore[attr-defined]
        if not live.any():
            break
        a, _ = model.predict(s[live])
        s[live] = u.next_state[s[live], a]  # type: ignore[attr-defined]
        steps[live] += 1
    optimal = bool(np.all(s == u.goal_state) and np.array_equal(steps, shortest))  # type: ignore[attr-defined]
    per_iter = timings.lstdq[1:] or timings.lstdq  # the first iteration is the warm-up
    return {
        "n_states": int(u.n_states),  # type: ignore[attr-defined]
        "n_actions": 4,
        "collect_s": timings.collect,
        "prepare_s": timings.prepare,
        "iter_s": statistics.median(per_iter),
        "iterations": len(timings.lstdq),
        "converged": model.converged,
        "optimal": optimal,
        "samples": model.samples,
        "goal": int(u.goal_state),  # type: ignore[attr-defined]
        "next_state": u.next_state,  # type: ignore[attr-defined]
        "distance": u.distance_to_goal,  # type: ignore[attr-defined]
        "tb_dir": model.logger.dir if logdir else None,
    }


def mushroom(result: dict[str, Any], repeats: int = 3, gamma: float = 0.9) -> dict[str, Any]:
    """Fit MushroomRL's LSPI on our samples ``repeats`` times.

    Returns the median time of one of its iterations (over all fits), its iteration count and
    whether its greedy policy is optimal.
    """
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    from mushroom_rl.algorithms.value import LSPI as MushroomLSPI
    from mushroom_rl.core import MDPInfo
    from mushroom_rl.features import Features
    from mushroom_rl.policy import EpsGreedy
    from mushroom_rl.utils import spaces as mspaces
    from mushroom_rl.utils.parameters import Parameter

    n_states, n_actions, smp = result["n_states"], result["n_actions"], result["samples"]
    eye = np.eye(n_states)
    phi = Features(n_outputs=n_states, function=lambda x: eye[int(x[0])])
    info = MDPInfo(mspaces.Discrete(n_states), mspaces.Discrete(n_actions), gamma, 100)
    agent = MushroomLSPI(
        info,
        EpsGreedy(epsilon=Parameter(0.0)),
        approximator_params={
            "input_shape": (n_states,),
            "output_shape": (n_actions,),
            "n_actions": n_actions,
        },
        features=phi,
    )
    dataset = [
        (np.array([s]), np.array([a]), float(r), np.array([s2]), bool(t), bool(t))
        for s, a, r, s2, t in zip(
            smp.observations.tolist(),
            smp.actions.tolist(),
            smp.rewards.tolist(),
            smp.next_observations.tolist(),
            smp.terminated.tolist(),
            strict=True,
        )
    ]
    stamps: list[float] = []
    set_weights = agent.approximator.set_weights

    def timed_set_weights(w: Any) -> None:
        stamps.append(time.perf_counter())
        set_weights(w)

    agent.approximator.set_weights = timed_set_weights
    per_iter: list[float] = []
    for _ in range(repeats):  # each fit starts from zero weights and runs to its own stop
        agent.approximator.set_weights(np.zeros(n_states * n_actions))
        stamps.clear()
        t0 = time.perf_counter()
        agent.fit(dataset)
        intervals = np.diff([t0, *stamps]).tolist()
        per_iter += intervals[1:] if len(intervals) > 1 else intervals
    # MushroomRL's weights are one block of n_states per action.
    w = agent.approximator.get_weights().reshape(n_actions, n_states).T
    greedy = w.argmax(axis=1)
    nxt, goal, dist = result["next_state"], result["goal"], result["distance"]
    live = np.arange(n_states) != goal
    ok = dist[nxt[np.arange(n_states), greedy]][live] == dist[live] - 1
    return {
        "iter_s": float(np.median(per_iter)),
        "iterations": len(stamps),
        "optimal": bool(ok.all()),
    }


def main(config: Config) -> dict[str, Any]:
    """Run every size; return the rows and whether each target holds."""
    peer_error = None
    if config.peer:
        try:
            os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
            import mushroom_rl  # noqa: F401
        except ImportError as e:
            peer_error = f"MushroomRL is not installed ({e}); to compare: {PEER_INSTALL}"
    rows = []
    for n, n_samples in zip(config.sizes, config.samples, strict=True):
        r = ours(n, n_samples, config.seed, config.logdir)
        row: dict[str, Any] = {"n": n, "n_samples": n_samples, **r}
        gib = peer_gib(n_samples, r["n_states"], r["n_actions"])
        if not config.peer:
            row["peer"] = "not run (--no-peer)"
        elif peer_error is not None:
            row["peer"] = "not installed"
        elif gib > config.peer_max_gib:
            row["peer"] = f"skipped: needs ~{gib:,.0f} GiB"
        else:
            row["peer"] = mushroom(r, repeats=config.peer_repeats)
        del row["samples"], row["next_state"], row["distance"]
        rows.append(row)
    if config.figure is not None:
        plot_curves(rows, config.figure)
    return {"rows": rows, "peer_error": peer_error}


def plot_curves(rows: list[dict[str, Any]], path: str) -> None:
    """Draw the per-iteration TensorBoard scalars of every run into one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), constrained_layout=True)
    tags = [
        ("train/policy_changes", "states whose greedy action changed"),
        ("train/relative_weight_change", "||w_new - w_old|| / ||w_new||"),
    ]
    for r in rows:
        acc = EventAccumulator(r["tb_dir"])
        acc.Reload()
        for ax, (tag, _) in zip(axes, tags, strict=True):
            events = acc.Scalars(tag)
            ax.plot(
                [e.step for e in events],
                [max(e.value, 1e-16) for e in events],
                marker=".",
                label=f"{r['n']}x{r['n']}",
            )
    for ax, (tag, label) in zip(axes, tags, strict=True):
        ax.set_yscale("symlog" if tag.endswith("changes") else "log")
        ax.set_xlabel("policy iteration (TensorBoard step)")
        ax.set_title(f"{tag}\n{label}", fontsize=9)
        ax.legend(fontsize=8)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _format(result: dict[str, Any]) -> str:
    table = []
    for r in result["rows"]:
        peer = r["peer"]
        if isinstance(peer, dict):
            peer_cells = [
                f"{peer['iter_s']:.3f}",
                str(peer["iterations"]),
                "yes" if peer["optimal"] else "no",
                f"{peer['iter_s'] / r['iter_s']:.0f}x",
            ]
        else:
            peer_cells = [peer, "", "", ""]
        table.append(
            [
                f"{r['n']}x{r['n']}",
                f"{r['n_samples']:,}",
                f"{r['collect_s']:.2f}",
                f"{r['prepare_s']:.3f}",
                f"{r['iter_s'] * 1e3:.1f}",
                str(r["iterations"]),
                "yes" if r["optimal"] else "no",
                *peer_cells,
            ]
        )
    header = [
        "grid",
        "samples",
        "collect s",
        "prepare s",
        "ours ms/iter",
        "iters",
        "optimal",
        "MushroomRL s/iter",
        "iters",
        "optimal",
        "ratio",
    ]
    return markdown_table(header, table, align=True)


def _targets(result: dict[str, Any]) -> list[str]:
    lines = []
    for r in result["rows"]:
        if r["n"] == 10 and isinstance(r["peer"], dict):
            ratio = r["peer"]["iter_s"] / r["iter_s"]
            ok = "met" if ratio >= 100 else "NOT met"
            lines.append(f"target >= 100x MushroomRL per iteration at 10x10: {ratio:.0f}x, {ok}")
        if r["n"] == 80:
            ok = "met" if r["iter_s"] < 0.05 and r["optimal"] else "NOT met"
            lines.append(
                f"target 80x80 under 0.05 s per iteration with an optimal greedy policy: "
                f"{r['iter_s']:.4f} s, optimal={'yes' if r['optimal'] else 'no'}, {ok}"
            )
    return lines


def run(args: argparse.Namespace) -> int:
    """Parse the flags, run the benchmark, print the table."""
    from smembed.benchmarks.common.errors import UsageError

    try:
        config = Config(
            sizes=list(args.sizes),
            samples=list(args.samples),
            seed=args.seed,
            peer=not args.no_peer,
            peer_max_gib=args.peer_max_gib,
            peer_repeats=args.peer_repeats,
            logdir=args.logdir,
            figure=args.figure,
        )
    except ValueError as e:
        raise UsageError(str(e)) from e
    result = main(config)
    print(
        "LSPI on open GridWorlds (goal in a corner, 4 actions, gamma 0.9, tabular features), "
        "uniform samples through reset(options=start) + step; iterate until the greedy policy "
        "stops changing."
    )
    print(
        "collect = sample collection through the env API; prepare = merging identical "
        "transitions and the fixed part of A (once per batch); ms/iter = median LSTDQ solve + "
        "greedy step; ratio = MushroomRL s/iter / ours on the same samples and features."
    )
    print(_format(result))
    for line in _targets(result):
        print(line)
    if config.figure is not None:
        print(f"per-iteration TensorBoard curves: {config.figure} (runs in {config.logdir})")
    if result["peer_error"]:
        print(result["peer_error"])
    return 0
