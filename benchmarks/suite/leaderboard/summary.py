"""The competence-format report's text: the verdict, the summary, the worked example.

``summary.md``, ``example.md`` (the worked example of ``docs/suite.md``), and
:func:`write_competence_report`, which builds the board and writes every file of the report.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.suite.definition import ORACLE, RANDOM, Suite
from smembed.benchmarks.suite.folder import not_run_lines
from smembed.benchmarks.suite.formatting import _ci, provenance
from smembed.benchmarks.suite.leaderboard.figures import (
    _heatmap_figure,
    _iqm_figure,
    _profiles_figure,
    _steps_figure,
)
from smembed.benchmarks.suite.leaderboard.metrics import (
    CRITERION,
    Board,
    _finite,
    _iqm,
    aggregate,
    build,
)
from smembed.benchmarks.suite.leaderboard.tables import (
    _write_csvs,
    compact,
    competence_rates,
    experiment_tables,
    leaderboard,
)
from smembed.benchmarks.suite.scores import MIN_RUNS


def verdict(board: Board) -> list[str]:
    """Return the verdict's sentences, by :data:`CRITERION` (with intervals)."""
    m = board.measures[0]
    ranked = [a for a in board.learners if board.rows[a]["ranked"]]
    if not ranked:
        return [
            f"No learner has {MIN_RUNS} competent runs on any experiment: there is no verdict "
            "(too few runs); the competence-rate table shows how far each got."
        ]
    # An IQM over fewer experiments is over other worlds: the headline's highest IQM is taken
    # among the learners ranked on the most experiments only (issue 30); the pairs compare all.
    sets = {a: tuple(board.ranked(a)) for a in ranked}
    top = max(sets.values(), key=lambda s: (len(s), sum(v == s for v in sets.values())))
    peers = [a for a in ranked if sets[a] == top]
    best = max(peers, key=lambda a: _finite(board.rows[a][m][0]))
    others = [a for a in ranked if a not in peers]
    lines = [
        f"Highest IQM geometry at competence among the learners ranked on the same, largest set "
        f"of experiments ({len(top)}, where each has {MIN_RUNS}+ competent runs): {best}, "
        f"{_ci(*board.rows[best][m])} ({m})."
        + (
            f" Ranked on other experiments, so compared in the pairs only: {', '.join(others)}."
            if others
            else ""
        )
    ]
    more = [p for p in board.pairs if p["verdict"] in ("X knows more", "Y knows more")]
    within = [p for p in board.pairs if p["verdict"] == "within the optimal-policy spread"]
    for p in more:
        x, y = (p["x"], p["y"]) if p["verdict"] == "X knows more" else (p["y"], p["x"])
        lines.append(
            f"{x} knows more geometry than {y}: P({p['x']} > {p['y']}) = "
            f"{_ci(p['p_x_better'], p['low'], p['high'])}, IQM difference "
            f"{abs(p['iqm_difference']):.3f} >= band width {p['band_width']:.3f} "
            f"({p['experiments']} shared experiment(s))."
        )
    if within:
        pairs = ", ".join(f"{p['x']}-{p['y']}" for p in within)
        lines.append(f"Within the optimal-policy spread (difference < band width): {pairs}.")
    if not more:
        lines.append("No pair of learners is told apart beyond that spread by the criterion.")
    return lines


def _world_lines(board: Board) -> list[list[Any]]:
    out = []
    for w in board.worlds:
        e = w["experiment"]
        if not w["ranked"]:
            out.append([e, "-", "too few runs for every learner", "-", "-"])
            continue
        best = w["best"]
        told = [c["y"] for c in w["against"] if c["verdict"] == "X knows more"]
        spread = [c["y"] for c in w["against"] if c["verdict"].startswith("within")]
        apart = [c["y"] for c in w["against"] if c["verdict"] == "not told apart"]
        parts = []
        if told:
            parts.append(f"more than {', '.join(told)}")
        if spread:
            parts.append(f"within the spread of {', '.join(spread)}")
        if apart:
            parts.append(f"not told apart from {', '.join(apart)}")
        rho = w["spearman"]
        steps = (
            f"fastest {w['fastest']} ({w['median_steps'][w['fastest']]:,.0f} steps); "
            f"Spearman(steps, geometry) = {rho:.2f} over {w['n_runs']} runs"
            if math.isfinite(rho)
            else f"fastest {w['fastest']}"
        )
        slow = "yes" if w["slow_knows_more"] else "no"
        out.append(
            [e, f"{best} {w['iqm'][best]:.3f}", "; ".join(parts) or "the only ranked learner",
             steps, slow]
        )  # fmt: skip
    return out


def summary(folder: Path, board: Board, info: dict[str, Any], trials: dict[str, Any]) -> Path:
    """Write ``summary.md``: verdict, leaderboard, comparisons, competence, steps, figures."""
    from smembed.benchmarks.common.tables import markdown_table

    seeds = sorted({int(t["seed"]) for t in trials.values()})
    poi = [
        [p["x"], p["y"], _ci(p["p_x_better"], p["low"], p["high"]),
         f"{p['iqm_difference']:+.3f}", f"{p['band_width']:.3f}", p["verdict"], p["experiments"]]
        for p in board.pairs
    ]  # fmt: skip
    lines = [
        f"### The geometry suite ({board.suite.tag}): at matched competence, whose policies know "
        "more geometry?",
        "",
        "*Claim (beyond the paper):* a policy that knows more geometry embeds its world closer to "
        "the truth. Each run's geometry is read at its first checkpoint of competence, on the "
        "scale 1 - E / E_random (0 = random walk on the same starts, 1 = perfect recovery), "
        f"primary measure `{board.measures[0]}`.",
        "",
        "**Here:** " + " ".join(verdict(board)),
        "",
        f"*Criterion:* {CRITERION}",
        "",
        leaderboard(board),
        "",
        "**Pairs** (shared experiments where both are ranked):",
        "",
        markdown_table(["X", "Y", "P(X > Y) [95% CI]", "IQM X - Y", "band width", "verdict",
                        "experiments"], poi) if poi else "(no two learners ranked on a shared "
        "experiment)",
        "",
        "**Per world** (geometry at competence; the best ranked learner against the others):",
        "",
        markdown_table(["experiment", "most geometry (IQM)", "against the others",
                        "steps to competence", "slow and knows more"], _world_lines(board)),
        "",
        f"**Competence rate** (competent runs of done runs; ranked from {MIN_RUNS}):",
        "",
        competence_rates(board),
        "",
    ]  # fmt: skip
    for fig in ("iqm.png", "heatmap.png", "steps.png", "profiles.png"):
        lines += [f"![{fig[:-4]}]({fig})", ""]  # relative to this file's own folder
    finished = sum(1 for t in trials.values() if t["status"] != "failed")
    planned = int(info.get("planned") or 0)
    if planned > finished:
        lines.append(
            f"- **Partial run: {finished} of {planned} planned trials finished**; `--resume` "
            "with the same command finishes the others."
        )
    lines += not_run_lines(folder)  # a learner added on fewer experiments or seeds
    lines += [
        "- IQM: interquartile mean over experiments x competent runs; 95 % stratified bootstrap "
        "intervals (experiments are the strata). Quality is aggregated per kind (each "
        "experiment's `quality`: SPL, success rate, or the normalised score (score - random) / "
        "(oracle - random)), never across kinds.",
        f"- The optimal-policy band: {board.suite.band} optimal policies per experiment and seed "
        "with random tie-breaks (GridWorld: a random shortest move per cell; RovingEye: the "
        "oracle aiming at a point drawn within half the goal radius of the goal; a PointMaze: "
        "the waypoint oracle with random shortest-path tie-breaks and aim points), on the same "
        "starts. The references are labelled by what is true by construction and are never ranked.",
        "- Learners ranked on different experiments (LSPI runs the grids only; DQN and QR-DQN "
        "no continuous moves; SAC and TD3 continuous ones only) are averaged over different "
        "worlds in the leaderboard: compare them through the pairs table, which uses the "
        "experiments both are ranked on.",
        "- Per-experiment tables: `experiments.md`; per-run scores: `scores.csv`; competence "
        "rates: `competence.csv`; pairs: `improvement.csv`.",
        *provenance(info, seeds, model=True),
        "",
    ]
    path = folder / "summary.md"
    path.write_text("\n".join(lines))
    return path


# -- the worked example (docs/suite.md) ----------------------------------------------------------
def example(board: Board, results: list[dict[str, Any]], where: str) -> str:
    """Return a worked example from this run: one competent run read the way the report reads it.

    The run: on the first experiment with a ranked learner, the best learner's competent run
    with the median geometry at competence; where none is ranked, the learner with the most
    competent runs on the first experiment that has one (its cell is then not ranked).
    """
    from smembed.benchmarks.common.tables import markdown_table
    from smembed.benchmarks.suite.scores import _float, _quality

    m = board.measures[0]
    world = next((w for w in board.worlds if w["ranked"]), None)
    if world is not None:
        e, a = world["experiment"], world["best"]
    else:
        cells = [(c.k, e, a) for e in board.experiments for a in board.learners
                 for c in [board.cell(a, e)] if c.k]  # fmt: skip
        if not cells:
            return f"(No run of `{where}` became competent: no worked example.)"
        _, e, a = max(cells, key=lambda t: (t[0], -board.experiments.index(t[1])))
    exp = board.suite.experiments[e]
    runs = sorted(
        (s for s in board.scores if s["algo"] == a and s["experiment"] == e and s["competent"]),
        key=lambda s: s["geometry_score"],
    )
    run = runs[(len(runs) - 1) // 2]
    trial = f"{e}|{a}|{run['seed']}"
    rows = sorted((r for r in results if r["trial"] == trial), key=lambda r: int(r["checkpoint"]))
    ref = {"random_score": math.nan, "oracle_score": math.nan}
    for r in results:
        if r["experiment"] == e and r["seed"] == str(run["seed"]) and r["algo"] in (RANDOM, ORACLE):
            ref[f"{r['algo']}_score"] = _float(r.get("mean_score"))
    e_random = run[f"random_{m}"]
    body = []
    for i, r in enumerate(rows):
        q, err = _quality(r, exp.quality, ref), _float(r.get(m))
        mark = " **<- competent**" if i == run["competence_checkpoint"] else ""
        body.append([r["checkpoint"], r["timesteps"], f"{q:.3f}{mark}", f"{err:.3f}",
                     f"{1 - err / e_random:.3f}"])  # fmt: skip
    cell = board.cell(a, e)
    band = [x for d in board.band.get(e, {}).get(m, {}).values() for x in d]
    lo, med, hi = np.percentile(band, [5, 50, 95]) if band else (math.nan,) * 3
    width = board.band_width(m, [e])
    lines = [
        f"From `{where}`: {a} on `{e}`, seed {run['seed']} (its median competent run there). "
        f"Competence is {exp.quality} >= {exp.competence:g}. The random walk's `{m}` on the same "
        f"starts is E_random = {e_random:.3f}, so each checkpoint's score is "
        f"1 - E / {e_random:.3f}:",
        "",
        markdown_table(["checkpoint", "timesteps", exp.quality, m, "1 - E / E_random"], body),
        "",
        f"The run is competent from checkpoint {run['competence_checkpoint']} "
        f"({run['steps_to_competence']:,.0f} steps: its steps to competence"
        + (
            "; its timesteps count policy iterations, and it collected its whole budget of "
            "samples before the first"
            if str(rows[int(run["competence_checkpoint"])]["timesteps"])
            != f"{run['steps_to_competence']:.0f}"
            else ""
        )
        + "), where its geometry "
        f"at competence is {run['geometry_score']:.3f}; at the final checkpoint it is "
        f"{run['final_geometry_score']:.3f}. Over its {cell.k} competent runs of {cell.n} "
        f"(`competent {cell.rate()}`), the cell's IQM is {_iqm(cell.scores[m]):.3f}"
        + ("" if cell.ranked else f" (not ranked: fewer than {MIN_RUNS} competent runs)")
        + ". The "
        f"optimal policies with random tie-breaks on this experiment score {med:.3f} "
        f"(5-95 % of the draws: {lo:.3f}-{hi:.3f}); the IQM over its seeds of one draw per seed "
        f"varies over a 5-95 % width of {width:.3f}: a difference between two learners' IQMs "
        "here smaller than that is within the optimal-policy spread.",
    ]
    return "\n".join(lines)


def write_competence_report(
    folder: Path,
    suite: Suite,
    results: list[dict[str, Any]],
    trials: dict[str, Any],
    info: dict[str, Any],
    reps: int = 2000,
) -> list[Path]:
    """Write the v1 report files into ``folder`` (module docstring); return their paths."""
    from smembed.benchmarks.suite.definition import SuiteError
    from smembed.benchmarks.suite.scores import competence_table

    scores = competence_table(results, trials, suite)
    if not scores:
        raise SuiteError(f"folder {folder} has no finished trial to report.")
    board = build(scores, trials, suite, reps)
    aggregate(board)
    paths = _write_csvs(folder, board)
    for name, text in (
        ("leaderboard.md", leaderboard(board)),
        ("leaderboard-readme.md", compact(board)),
        ("experiments.md", competence_rates(board) + "\n\n" + experiment_tables(board)),
        ("example.md", example(board, results, folder.as_posix())),
    ):
        (folder / name).write_text(text + "\n")
        paths.append(folder / name)
    paths += [f(folder, board) for f in (_iqm_figure, _profiles_figure, _heatmap_figure,
                                         _steps_figure)]  # fmt: skip
    paths.append(summary(folder, board, info, trials))
    return paths
