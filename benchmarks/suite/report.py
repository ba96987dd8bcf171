"""``smembed suite report [DIR]``: the leaderboard, per-experiment tables and figures of a run.

Reads ``results.csv``, ``trials.csv`` and ``suite.yml`` of a run folder, scores every finished
trial (:mod:`benchmarks.suite.scores`) and aggregates per algorithm with rliable's estimators
(:mod:`benchmarks.suite.stats`): IQM over experiments x seeds with stratified bootstrap 95 %
intervals, probability of improvement between every pair, performance profiles. Writes, into
the folder: ``scores.csv`` (one row per trial), ``leaderboard.md``, ``experiments.md``,
``improvement.csv``, ``iqm.png``, ``profiles.png``, ``heatmap.png`` and ``summary.md`` (the form
of ``results/*/summary.md``). The references (random walk 0, oracle 1 by construction) are
listed apart and kept out of ranks, orderings and the verdict. A learner whose trials failed is
listed as failed, with the first error, in the leaderboard and in ``summary.md``.

Before anything is scored, the tables are checked against each other and every finished
trial's recorded definition against the folder's ``suite.yml`` (a trial that ran with another
definition: one line naming the field, the value it ran with and the one ``suite.yml`` gives).
The report's files are one write (:func:`~smembed.benchmarks.common.io.replacing_outputs`): the
previous report stays until the new one is whole, so a signal or a full disk leaves the
previous files, never half of them; the folder is locked meanwhile.
"""

from __future__ import annotations

import math
import shlex
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from smembed.benchmarks.common.io import FolderLock, replacing_outputs, write_text_atomic
from smembed.benchmarks.suite import fingerprint
from smembed.benchmarks.suite.definition import REFERENCES, Suite, SuiteError, load_suite
from smembed.benchmarks.suite.folder import scale_of
from smembed.benchmarks.suite.formatting import _ci, _ms, first_errors, provenance, readme_run
from smembed.benchmarks.suite.plan import check_names
from smembed.benchmarks.suite.runner import (
    DONE,
    RESULTS,
    RUN_INFO,
    SUITE_COPY,
    TRIALS,
    check_tables,
    read_info,
    read_trials,
)
from smembed.benchmarks.suite.scores import score_table

#: Thresholds of the performance profiles (geometry score).
TAUS = np.linspace(-0.25, 1.25, 61)


#: The files of a run folder that the run writes (the report's inputs, never moved by it).
INPUTS = (RESULTS, TRIALS, SUITE_COPY, RUN_INFO, fingerprint.DEFINITIONS)


def _is_input(name: str) -> bool:
    return name in INPUTS or ".damaged-" in name


def _holds_a_run(folder: Path) -> None:
    if not (folder / RESULTS).exists() or not (folder / SUITE_COPY).exists():
        raise SuiteError(f"folder {folder} holds no suite run (no {RESULTS} and {SUITE_COPY}).")


def _load(folder: Path) -> tuple[Suite, list[dict[str, str]], dict[str, dict[str, str]], dict]:
    """Read a run folder, checked.

    A table that is not intact, or a trial whose recorded definition is not the folder's
    ``suite.yml``, is a :class:`SuiteError` naming it.
    """
    _holds_a_run(folder)
    suite = load_suite(folder / SUITE_COPY)
    check_names(suite)
    info = read_info(folder)
    verdict, results, trials = check_tables(folder)
    if not verdict.ok:
        more = len(verdict.problems) - 1
        also = f" (and {more} more problem{'s' * (more > 1)})" if more else ""
        raise SuiteError(
            f"{folder}/{verdict.problems[0]}{also}; nothing is reported from a damaged run. "
            f"`{_resume_command(info, folder)}` runs the damaged trials again."
        )
    by_id = {r["trial"]: r for r in trials.rows}
    _check_definitions(folder, suite, info, by_id)
    return suite, results.rows, by_id, info


def _resume_command(info: dict[str, Any], folder: Path) -> str:
    """Return the run's command with ``-o`` the folder given (a copy resumes itself), resumed."""
    parts = shlex.split(info.get("command") or "smembed suite run")
    for i, part in enumerate(parts[:-1]):
        if part in ("-o", "--output"):
            parts[i + 1] = str(folder)
            break
    else:
        parts += ["-o", str(folder)]
    return shlex.join([*parts, "--resume"])


def _check_definitions(
    folder: Path, suite: Suite, info: dict[str, Any], trials: dict[str, dict[str, str]]
) -> None:
    """Refuse a folder whose ``suite.yml`` defines a finished trial otherwise than it ran."""
    done = {k: v for k, v in trials.items() if v.get("status") in DONE}
    printed = {k: v for k, v in done.items() if v.get(fingerprint.COLUMN)}
    problem = fingerprint.compare(
        suite, printed, fingerprint.read_definitions(folder),
        scale_of(suite, bool(info.get("quick"))), "ran with", f"{folder / SUITE_COPY} gives",
        entries=False,  # the hyperparameter files are not the folder's
    )  # fmt: skip
    if problem:
        raise SuiteError(
            f"{folder}: {problem}; nothing is reported from a folder whose {SUITE_COPY} is not "
            "the definition its trials ran with (put back the one it was made with)."
        )
    if len(printed) < len(done):
        print(
            f"report: {len(done) - len(printed)} trials of {folder} predate definition "
            f"fingerprints: its {SUITE_COPY} is taken as the definition they ran with",
            file=sys.stderr,
            flush=True,
        )


def aggregate(
    scores: list[dict[str, Any]], experiments: list[str], reps: int = 2000
) -> dict[str, dict[str, Any]]:
    """Per algorithm: IQM geometry score and quality with intervals, mean rank, task arrays."""
    from scipy.stats import rankdata

    from smembed.benchmarks.suite.stats import iqm_interval

    algos = list(dict.fromkeys(s["algo"] for s in scores))
    per: dict[str, dict[str, list[float]]] = {a: defaultdict(list) for a in algos}
    qual: dict[str, dict[str, list[float]]] = {a: defaultdict(list) for a in algos}
    for s in scores:
        per[s["algo"]][s["experiment"]].append(s["geometry_score"])
        qual[s["algo"]][s["experiment"]].append(s["quality"])
    learners = [a for a in algos if a not in REFERENCES]
    ranks: dict[str, list[float]] = defaultdict(list)
    for e in experiments:
        present = [a for a in learners if np.isfinite(per[a].get(e, [np.nan])).any()]
        if len(present) < 2:
            continue
        means = [np.nanmean(per[a][e]) for a in present]
        for a, r in zip(present, rankdata([-m for m in means]), strict=True):
            ranks[a].append(float(r))
    out = {}
    for a in algos:
        tasks = [np.array(per[a][e]) for e in experiments if e in per[a]]
        qtasks = [np.array(qual[a][e]) for e in experiments if e in qual[a]]
        out[a] = {
            "geometry": iqm_interval(tasks, reps=reps),
            "quality": iqm_interval(qtasks, reps=reps),
            "mean_rank": float(np.mean(ranks[a])) if ranks.get(a) else math.nan,
            "tasks": {e: np.array(per[a][e]) for e in experiments if e in per[a]},
            "n_runs": sum(len(t) for t in tasks),
        }
    return out


def write_report(folder: str | Path, reps: int = 2000) -> list[Path]:
    """Write the report files into ``folder``; return their paths.

    The folder is locked while the report is written (a driver writing it: one line naming
    it); the previous report stays until the new one is whole (the module docstring). The
    run is read and checked before the previous report is moved aside: a bad folder is an
    error that touched nothing, and the imports its check makes (the agents, so torch) are
    done before a signal can arrive while files are in motion (a signal raised inside torch's
    C++ import aborts the process, skipping the clean-up).
    """
    folder = Path(folder)
    _holds_a_run(folder)
    lock = FolderLock(folder, "smembed suite report", f"folder {folder}", SuiteError)
    with lock:
        loaded = _load(folder)
        with replacing_outputs(folder, keep=_is_input):
            return _write_report(folder, loaded, reps)


def _write_report(folder: Path, loaded: tuple, reps: int) -> list[Path]:
    suite, rows, trials, info = loaded
    if suite.levels_format:  # the geometry-v3 format: geometry read at quality levels
        from smembed.benchmarks.suite.leaderboard import write_levels_report

        return write_levels_report(folder, suite, rows, trials, info, reps)
    if suite.competence:  # the geometry-v1 format: geometry at matched competence
        from smembed.benchmarks.suite.leaderboard import write_competence_report

        return write_competence_report(folder, suite, rows, trials, info, reps)
    scores = score_table(rows, trials, suite)
    if not scores:
        raise SuiteError(f"folder {folder} has no finished trial to report.")
    experiments = [e for e in suite.experiments if any(s["experiment"] == e for s in scores)]
    agg = aggregate(scores, experiments, reps)
    learners = sorted(
        (a for a in agg if a not in REFERENCES),
        key=lambda a: -agg[a]["geometry"][0] if math.isfinite(agg[a]["geometry"][0]) else math.inf,
    )
    paths = [_write_scores(folder, scores)]
    status = defaultdict(lambda: defaultdict(int))  # type: ignore[var-annotated]
    for t in trials.values():
        status[t["algo"]][t["status"]] += 1
    board = _leaderboard(agg, learners, status, first_errors(trials))
    write_text_atomic(folder / "leaderboard.md", board + "\n")
    paths.append(folder / "leaderboard.md")
    exp_md = _experiment_tables(scores, suite, experiments, learners)
    write_text_atomic(folder / "experiments.md", exp_md + "\n")
    paths.append(folder / "experiments.md")
    poi = _improvement(agg, learners, experiments, reps)
    paths.append(_write_poi(folder, poi))
    paths += _figures(folder, agg, learners, experiments, scores)
    paths.append(_summary(folder, suite, info, agg, learners, poi, board, status))
    return paths


def _write_scores(folder: Path, scores: list[dict[str, Any]]) -> Path:
    from smembed.benchmarks.common.tables import write_csv

    return write_csv(folder / "scores.csv", scores)


def _leaderboard(
    agg: dict[str, Any], learners: list[str], status: Any, errors: dict[str, str]
) -> str:
    """Return the leaderboard; a learner whose trials all failed is a row with the error."""
    from smembed.benchmarks.common.tables import markdown_table

    def trials(a: str) -> str:
        s = status.get(a, {})
        return f"{s.get('done', 0)} done" + "".join(
            f", {s[k]} {k}" + (f" ({errors[a]})" if k == "failed" and a in errors else "")
            for k in ("skipped", "failed")
            if s.get(k)
        )

    def row(a: str, label: str) -> list[Any]:
        g, q = agg[a]["geometry"], agg[a]["quality"]
        rank = agg[a]["mean_rank"]
        ranked = "-" if not math.isfinite(rank) else f"{rank:.2f}"
        return [label, _ci(*g), _ci(*q), ranked, len(agg[a]["tasks"]), trials(a)]

    header = [
        "algorithm",
        "IQM geometry score [95% CI]",
        "IQM quality [95% CI]",
        "mean rank",
        "experiments",
        "trials",
    ]
    body = [row(a, a) for a in learners]
    body += [
        [f"{a} (failed: {errors[a]})", "-", "-", "-", 0, trials(a)]
        for a in errors
        if a not in agg and a not in REFERENCES
    ]
    body += [
        row(a, f"{a} (reference: {0 if a == 'random' else 1} by construction)")
        for a in REFERENCES
        if a in agg
    ]
    return markdown_table(header, body)


def _experiment_tables(
    scores: list[dict[str, Any]], suite: Suite, experiments: list[str], learners: list[str]
) -> str:
    from smembed.benchmarks.common.tables import markdown_table

    m = suite.measures
    parts = []
    for e in experiments:
        exp = suite.experiments[e]
        header = ["algorithm", "geometry score", exp.quality]
        for name in m:
            header += [f"final {name}", f"AUC {name}", f"Spearman ({exp.quality}, {name})"]
        body = []
        for a in [*learners, *REFERENCES]:
            ss = [s for s in scores if s["experiment"] == e and s["algo"] == a]
            if not ss:
                continue
            line = [a, _ms([s["geometry_score"] for s in ss]), _ms([s["quality"] for s in ss])]
            for name in m:
                line += [
                    _ms([s[f"final_{name}"] for s in ss]),
                    _ms([s[f"auc_{name}"] for s in ss]),
                    _ms([s[f"spearman_{name}"] for s in ss]),
                ]
            body.append(line)
        desc = f" ({exp.description})" if exp.description else ""
        parts.append(
            f"#### {e}{desc}\n\n`{exp.env}` {exp.env_kwargs}\n\n" + markdown_table(header, body)
        )
    return "\n\n".join(parts)


def _improvement(
    agg: dict[str, Any], learners: list[str], experiments: list[str], reps: int
) -> list[dict[str, Any]]:
    from smembed.benchmarks.suite.stats import probability_of_improvement

    out = []
    for i, a in enumerate(learners):
        for b in learners[i + 1 :]:
            common = [e for e in experiments if e in agg[a]["tasks"] and e in agg[b]["tasks"]]
            if not common:
                continue
            p, lo, hi = probability_of_improvement(
                [agg[a]["tasks"][e] for e in common],
                [agg[b]["tasks"][e] for e in common],
                reps=reps,
            )
            out.append(
                {"x": a, "y": b, "p_x_better": p, "low": lo, "high": hi, "experiments": len(common)}
            )
    return out


def _write_poi(folder: Path, poi: list[dict[str, Any]]) -> Path:
    from smembed.benchmarks.common.tables import write_csv

    return write_csv(folder / "improvement.csv", poi or [{"x": "", "y": "", "p_x_better": None}])


def _figures(
    folder: Path,
    agg: dict[str, Any],
    learners: list[str],
    experiments: list[str],
    scores: list[dict[str, Any]],
) -> list[Path]:
    """Write the v0 report's figures (IQM bars, performance profiles, heatmap); return them."""
    return [
        _iqm_figure(folder, agg, learners),
        _profiles_figure(folder, agg, learners),
        _heatmap_figure(folder, learners, experiments, scores),
    ]


def _iqm_figure(folder: Path, agg: dict[str, Any], learners: list[str]) -> Path:
    from matplotlib.figure import Figure

    from smembed.embedding.figures import DPI, save_figure

    names = [*learners, *(r for r in REFERENCES if r in agg)]
    fig = Figure(figsize=(9, 0.45 * len(names) + 1.4), dpi=DPI)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, key, title in zip(
        axes, ("geometry", "quality"), ("geometry score", "quality"), strict=True
    ):
        ends = [v for a in names for v in agg[a][key] if math.isfinite(v)]
        lo_x, hi_x = min([0.0, *ends]), max([1.0, *ends])
        pad = 0.06 * (hi_x - lo_x)
        ax.set_xlim(lo_x - pad, hi_x + pad)  # every bar inside the axes
        for y, a in enumerate(names):
            p, lo, hi = agg[a][key]
            if math.isfinite(p):
                color = "0.6" if a in REFERENCES else "tab:blue"
                ax.barh(y, max(hi - lo, 1e-3), left=lo, height=0.6, color=color, alpha=0.5)
                ax.plot([p, p], [y - 0.3, y + 0.3], color="k")
        ax.set_yticks(range(len(names)), names)
        ax.set_xlabel(f"IQM {title} (95% CI)")
    axes[0].invert_yaxis()  # shared: the first learner on top
    fig.suptitle("IQM over experiments x seeds, 95 % CI (0 = random walk, 1 = oracle)",
                 fontsize="medium")  # fmt: skip
    fig.tight_layout()
    return save_figure(fig, folder / "iqm.png", palette=True)


def _profiles_figure(folder: Path, agg: dict[str, Any], learners: list[str]) -> Path:
    from matplotlib.figure import Figure

    from smembed.benchmarks.suite.stats import performance_profile
    from smembed.embedding.figures import DPI, save_figure

    fig = Figure(figsize=(6, 4), dpi=DPI)
    ax = fig.subplots()
    for a in learners:
        prof, lo, hi = performance_profile(list(agg[a]["tasks"].values()), TAUS, reps=500)
        (line,) = ax.plot(TAUS, prof, label=a)
        ax.fill_between(TAUS, lo, hi, color=line.get_color(), alpha=0.15)
    ax.set_xlabel(r"geometry score $\tau$ (0 random walk, 1 oracle)")
    ax.set_ylabel(r"fraction of runs with score $> \tau$")
    ax.legend(fontsize="small")
    fig.tight_layout()
    return save_figure(fig, folder / "profiles.png", palette=True)


def _heatmap_figure(
    folder: Path, learners: list[str], experiments: list[str], scores: list[dict[str, Any]]
) -> Path:
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    from smembed.embedding.figures import DPI, save_figure

    grid = np.full((len(learners), len(experiments)), np.nan)
    for i, a in enumerate(learners):
        for j, e in enumerate(experiments):
            v = [s["geometry_score"] for s in scores if s["algo"] == a and s["experiment"] == e]
            v = [x for x in v if math.isfinite(x)]
            grid[i, j] = np.mean(v) if v else np.nan
    fig = Figure(figsize=(1.0 * len(experiments) + 3, 0.5 * len(learners) + 2), dpi=DPI)
    ax = fig.subplots()
    im = ax.imshow(np.ma.masked_invalid(grid), cmap="viridis", vmin=0, vmax=1, aspect="auto")
    for (i, j), v in np.ndenumerate(grid):
        if not math.isfinite(v):  # skipped: grey, hatched, labelled
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor="0.85", hatch="//",
                                   edgecolor="0.6", lw=0))  # fmt: skip
        color = "k" if not math.isfinite(v) or v >= 0.5 else "w"
        text = "skipped" if not math.isfinite(v) else f"{v:.2f}"
        ax.text(j, i, text, ha="center", va="center", fontsize="x-small", color=color)
    ax.set_xticks(range(len(experiments)), experiments, rotation=35, ha="right")
    ax.set_yticks(range(len(learners)), learners)
    fig.colorbar(im, ax=ax, label="mean geometry score")
    ax.set_title("Mean geometry score per learner and experiment (grey: skipped)",
                 fontsize="medium")  # fmt: skip
    fig.tight_layout()
    return save_figure(fig, folder / "heatmap.png", palette=True)


def _verdict(agg: dict[str, Any], learners: list[str], poi: list[dict[str, Any]]) -> str:
    ranked = [a for a in learners if math.isfinite(agg[a]["geometry"][0])]
    if not ranked:
        return "no learner has a geometry score."
    best = ranked[0]
    g = agg[best]["geometry"]
    text = f"{best} has the highest IQM geometry score, {_ci(*g)}"
    if len(ranked) > 1:
        second = ranked[1]
        pair = next((p for p in poi if p["x"] == best and p["y"] == second), None)
        if pair is not None:
            sure = "an interval above 0.5" if pair["low"] > 0.5 else "an interval that holds 0.5"
            text += (
                f"; P({best} > {second}) = {_ci(pair['p_x_better'], pair['low'], pair['high'])}"
                f" ({sure})"
            )
    return text + "."


def _partial(folder: Path, info: dict[str, Any]) -> list[str]:
    """Return the summary's line saying how many planned trials finished, if not all did."""
    finished = sum(1 for t in read_trials(folder).values() if t["status"] != "failed")
    planned = int(info.get("planned") or 0)
    if planned > finished:
        return [
            f"- **Partial run: {finished} of {planned} planned trials finished** (the plan goes "
            "seed by seed); `--resume` with the same command finishes the others.",
        ]
    return []


def _summary(
    folder: Path,
    suite: Suite,
    info: dict[str, Any],
    agg: dict[str, Any],
    learners: list[str],
    poi: list[dict[str, Any]],
    board: str,
    status: Any,
) -> Path:
    from smembed.benchmarks.common.tables import markdown_table

    seeds = sorted({int(t["seed"]) for t in read_trials(folder).values()})
    poi_rows = [
        [p["x"], p["y"], _ci(p["p_x_better"], p["low"], p["high"]), p["experiments"]] for p in poi
    ]
    lines = [
        f"### The geometry suite ({suite.tag}): which learner's policies know most geometry?",
        "",
        "*Claim (beyond the paper):* a policy that knows more geometry embeds its world closer "
        "to the truth; the geometry score puts each experiment's final Procrustes error on one "
        "scale, 0 = random walk, 1 = oracle (same starts).",
        "",
        f"**Here:** {_verdict(agg, learners, poi)}",
        "",
        board,
        "",
        markdown_table(["X", "Y", "P(X > Y) [95% CI]", "experiments"], poi_rows)
        if poi_rows
        else "",
        "",
    ]
    for fig in ("iqm.png", "profiles.png", "heatmap.png"):
        lines += [f"![suite]({fig})", ""]  # relative to summary.md's own folder
    lines += _partial(folder, info)
    lines += [
        "- IQM: interquartile mean over experiments x seeds; 95 % stratified bootstrap "
        "intervals (experiments are the strata); mean rank over the experiments each learner ran "
        "(1 = best); quality is SPL on GridWorld, the mean score on RovingEye (docs/suite.md).",
        "- A learner that cannot act in some experiments (LSPI has no continuous actions or "
        "image features, DQN and QR-DQN no continuous actions) is aggregated over the "
        "experiments it ran (the `experiments` column), so two rows are comparable only on "
        "those they share: P(X > Y) uses the shared experiments alone.",
        "- Per-experiment tables: `experiments.md`; per-trial scores: `scores.csv` (beside this "
        "file).",
        *provenance(info, seeds),
        "",
    ]
    path = folder / "summary.md"
    write_text_atomic(path, "\n".join(lines))
    return path


def readme_section(folder: Path, link: Path | None = None) -> str:
    """Return the README's Leaderboard section: table, command, suite version, seeds, machine.

    ``smembed reproduce readme`` puts it between the README's ``leaderboard`` markers; ``link``
    is ``folder`` as the README reaches it (default: ``folder`` itself).
    """
    if (folder / SUITE_COPY).exists() and load_suite(folder / SUITE_COPY).levels_format:
        from smembed.benchmarks.suite.leaderboard import levels_readme_section

        return levels_readme_section(folder, link)
    short = folder / "leaderboard-readme.md"  # the v1 report's short form (the README is short)
    board = (short if short.exists() else folder / "leaderboard.md").read_text().strip()
    where = (folder if link is None else link).as_posix()
    partial, run = readme_run(folder)
    scale = "IQM over experiments x seeds, 0 = random walk, 1 = oracle"
    if (folder / SUITE_COPY).exists() and load_suite(folder / SUITE_COPY).competence:
        scale = (
            "IQM geometry at competence over competent runs (0 = random walk, 1 = perfect "
            "recovery; ranked from 5 competent runs)"
        )
    return (
        "## Leaderboard\n\nThe geometry suite ([docs/suite.md](docs/suite.md)): "
        f"{scale}.{partial}\n\n"
        f"{board}\n\n{run}. Details: [`{where}/summary.md`]({where}/summary.md)."
    )
