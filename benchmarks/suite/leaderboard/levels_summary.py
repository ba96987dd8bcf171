"""The levels report's summary and its entry: :func:`write_levels_report`.

``summary.md`` states the claim, the verdicts per domain with their intervals, which differences
are within the spread, which verdicts depend on the level, whether the answer is the same on
every domain, what each domain can and cannot tell apart, and the provenance;
:func:`write_levels_report` builds the boards and the judgments once and writes every file of a
levels-format folder (geometry-v3).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from smembed.benchmarks.suite.definition import Suite
from smembed.benchmarks.suite.formatting import _ci, provenance
from smembed.benchmarks.suite.leaderboard.diagnostics import diagnostics_md
from smembed.benchmarks.suite.leaderboard.levels import LevelBoards, build_levels
from smembed.benchmarks.suite.leaderboard.levels_figures import write_figures
from smembed.benchmarks.suite.leaderboard.levels_tables import (
    SCALE,
    compact,
    experiments_md,
    leaderboard,
    levels_line,
)
from smembed.benchmarks.suite.leaderboard.verdicts import (
    ALL,
    CREDIT,
    KNOWS,
    NULLS,
    SATURATED,
    Scope,
    conflicts,
    credit_flags,
    credited,
    domains,
    flag_text,
    headline,
    judge_scopes,
    pair_rows,
    pair_sentence,
    reread,
    winner,
)
from smembed.benchmarks.suite.reading import (
    LANDING,
    LANDING_CHECK,
    MARGIN,
    RULE,
    SPACING,
    SPACING_RULE,
    adjacent_levels,
)
from smembed.benchmarks.suite.scores import MIN_RUNS

#: Figures of the levels report, in the summary's order (``poi.png`` sits by the pairs).
FIGURES = ("profiles.png", "iqm.png", "curves.png", "heatmap.png", "steps.png")
DOMAIN_NAMES = {"grid": "on the grids", "eye": "on the eye", "maze": "in the mazes"}


def _where(name: str) -> str:
    return DOMAIN_NAMES.get(name, f"on {name}")


def scope_lines(scope: Scope, level: str) -> list[str]:
    """One domain's verdicts: who knows more (with intervals), the spread, the level's say."""
    if not scope.pairs:
        why = "every experiment is flagged" if scope.flagged and not scope.experiments else (
            f"no two learners have {MIN_RUNS} runs that reached {level} on a shared "
            "experiment")  # fmt: skip
        return [f"no verdict ({why})"]
    if scope.saturated.get(level):
        return [f"cannot separate learners at {level} ({scope.saturated[level]})"]
    if not scope.experiments:
        return [f"not judged: a null model embeds {', '.join(scope.flagged)} as well as the "
                "oracle"]  # fmt: skip
    out = [pair_sentence(p) for p in scope.pairs if winner(p) is not None]
    within = [f"{p['x']}-{p['y']} ({p['iqm_difference']:+.3f} < {p['margin']:.3f})"
              for p in scope.pairs if p["verdict"] == "within the spread"]  # fmt: skip
    if within:
        out.append("within the spread: " + ", ".join(within))
    depends = [_depends(p) for p in scope.pairs if p["verdict"] == "depends on the level"]
    if depends:
        out.append("depends on the level: " + "; ".join(depends))
    spaced = [f"{p['x']}-{p['y']} ({p['verdict_all']} on all snapshots, {p['verdict_half']} on "
              "every other)" for p in scope.pairs if p["verdict"] == SPACING]  # fmt: skip
    if spaced:
        out.append(f"{SPACING}: " + "; ".join(spaced))
    landed = [f"{p['x']}-{p['y']} ({p['verdict_before_landing']} before the landing check)"
              for p in scope.pairs if p["verdict"] == LANDING]  # fmt: skip
    if landed:
        out.append(f"{LANDING}: " + "; ".join(landed))
    apart = [f"{p['x']}-{p['y']}" for p in scope.pairs if p["verdict"] == "not told apart"]
    if apart:
        out.append("not told apart: " + ", ".join(apart))
    if not any(winner(p) for p in scope.pairs):
        out.insert(0, "no learner knows more geometry than another here")
    return out


def _depends(p: dict[str, Any]) -> str:
    at = p.get("reversed_at") or []
    won = "X" if p["primary_verdict"] == "X knows more" else "Y"
    a = p["x"] if won == "X" else p["y"]
    b = p["y"] if won == "X" else p["x"]
    how = f"reverses at {', '.join(at)}" if at else "no adjacent level checks it"
    return f"{a} above {b} at the primary level, {how}"


def _domain_section(lb: LevelBoards, scopes: Sequence[Scope]) -> list[str]:
    lines = []
    for s in scopes:
        if s.name == ALL:
            continue
        mg = lb.margin(s.experiments)[0] if s.experiments else float("nan")
        head = (
            f"- **{_where(s.name).capitalize()}** ({len(s.experiments)} experiment(s) judged"
            + (f", {len(s.flagged)} flagged" if s.flagged else "")
            + (f"; margin {mg:.3f}" if s.experiments else "")
            + "): "
        )
        lines.append(head + "; ".join(scope_lines(s, lb.primary)) + ".")
    return lines


def _can_tell(lb: LevelBoards, scopes: Sequence[Scope], flags: Mapping[str, Any]) -> list[str]:
    """Return what each domain can and cannot tell apart, one line each."""
    lines = []
    for s in scopes:
        if s.name == ALL:
            continue
        parts = []
        told = sum(1 for p in s.pairs if p["verdict"] in KNOWS)
        if s.experiments:
            parts.append(f"{told} of {len(s.pairs)} pair(s) told apart at {lb.primary}")
        for level, why in s.saturated.items():
            parts.append(f"cannot separate learners at {level} ({why})")
        for e in s.flagged:
            parts.append(flag_text(e, flags[e]))
        lines.append(f"- {s.name}: " + ("; ".join(parts) or "nothing to judge") + ".")
    return lines


def _same_answer(scopes: Sequence[Scope]) -> str:
    clash = conflicts(scopes)
    if clash:
        return "**Not the same answer on every domain:** " + "; ".join(clash) + "."
    judged = [s for s in scopes if s.name != ALL and s.experiments and s.pairs]
    if len(judged) < 2:
        return (
            "**The same answer on every domain?** Fewer than two domains have pairs to judge: "
            "the question cannot be asked of this run."
        )
    return (
        "**The same answer on every domain?** No learner knows more geometry than another on "
        "one domain and less on another; a verdict on one domain with no verdict on another "
        "is listed per domain above."
    )


def _pairs_table(scope: Scope, near: Sequence[str]) -> str:
    from smembed.benchmarks.common.tables import markdown_table

    body = [
        [p["x"], p["y"], _ci(p["p_x_better"], p["low"], p["high"]),
         _ci(p["iqm_difference"], p["difference_low"], p["difference_high"]),
         f"{p['margin']:.3f} ({p['margin_by']})", p["primary_verdict"],
         *(_signed(p.get(f"difference_{k}", math.nan)) for k in near), p["verdict"],
         p["experiments"]]
        for p in scope.pairs
    ]  # fmt: skip
    header = ["X", "Y", "P(X > Y) [95% CI]", "IQM X - Y [95% CI]", "margin (set by)",
              "at the primary level", *(f"X - Y at {k}" for k in near), "verdict",
              "experiments"]  # fmt: skip
    return markdown_table(header, body) if body else "(no two learners ranked together)"


def _signed(v: float) -> str:
    return f"{v:+.3f}" if math.isfinite(v) else "-"


def summary_md(
    lb: LevelBoards,
    scopes: Sequence[Scope],
    flags: Mapping[str, Any],
    board_md: str,
    context: tuple[dict[str, Any], Mapping[str, Any], list[dict[str, Any]]],
) -> str:
    """Return ``summary.md`` (module docstring); ``context`` is (info, trials, reread rows)."""
    info, trials, rows = context
    every = next(s for s in scopes if s.name == ALL)
    near = adjacent_levels(lb.suite.reading.levels if lb.suite.reading else {}, lb.primary)
    mine = [r for r in rows if r["scope"] == ALL]
    changed, turned = sum(r["reversed"] for r in mine), sum(r["turned"] for r in mine)
    spacing = lb.suite.reading is not None and lb.suite.reading.spacing_check
    landing = lb.suite.reading is not None and lb.suite.reading.landing_check
    names = [_where(d) for d in domains(lb.board.experiments)]
    where = " and ".join(names) if len(names) == 2 else ", ".join(names)
    lines = [
        f"### The geometry suite ({lb.suite.tag}): at matched quality, whose policies know more "
        f"geometry {where}?", "",
        "*Claim (beyond the paper):* a policy that knows more geometry embeds its world closer "
        "to the truth. Each run is read where its quality first reaches each level "
        f"({levels_line(lb)}), on the scale {SCALE}, primary measure `{lb.measure}`; learners "
        "are compared at the same quality, never at a checkpoint.", "",
        "**Here:** " + headline(every, lb.primary)[0].upper() + headline(every, lb.primary)[1:]
        + ".", "",
        "**Per domain** (pairs on each domain's experiments, at the primary level):", "",
        *_domain_section(lb, scopes), "",
        _same_answer(scopes), "",
        "**What each domain can and cannot tell apart:**", "",
        *_can_tell(lb, scopes, flags), "",
        f"*Margin:* {MARGIN}", "", f"*Rule:* {RULE}", "",
        *([f"*Spacing check:* {SPACING_RULE}", ""] if spacing else []),
        *([f"*Landing check:* {LANDING_CHECK}", ""] if landing else []),
        f"*Null models:* {CREDIT}", "",
        f"*Saturation:* {SATURATED}", "",
        board_md, "",
        "**Pairs** (every experiment that can credit knowledge, at the primary level; per "
        "domain in `pairs.csv`):", "",
        _pairs_table(every, near), "",
        "![poi](poi.png)", "",
        *(line for fig in FIGURES for line in (f"![{fig[:-4]}]({fig})", "")),
        f"- Re-read with half the snapshots: of {len(every.pairs)} pair(s), a verdict of knowing "
        f"more appeared, vanished or turned in {changed}, and turned (the other learner, or "
        f"within the spread) in {turned} (target 0)"
        + ("; the spacing check withheld every verdict that differed, so no printed verdict "
           "differs (true by construction)" if spacing else "")
        + " (`diagnostics.md`, `reread.csv`).",
        *_partial(info, trials),
        "- Per-experiment tables: `experiments.md`; per-run reads: `scores.csv`; pairs: "
        "`pairs.csv`; the re-read: `reread.csv`; diagnostics of the reading and the "
        "measurement's cost: `diagnostics.md`.",
        *provenance(info, sorted({int(t["seed"]) for t in trials.values()}), model=True),
        "",
    ]  # fmt: skip
    return "\n".join(lines)


def _partial(info: dict[str, Any], trials: Mapping[str, Any]) -> list[str]:
    finished = sum(1 for t in trials.values() if t["status"] != "failed")
    planned = int(info.get("planned") or 0)
    if planned > finished:
        return [f"- **Partial run: {finished} of {planned} planned trials finished**; "
                "`--resume` with the same command finishes the others."]  # fmt: skip
    return []


def write_levels_report(
    folder: Path,
    suite: Suite,
    results: list[dict[str, Any]],
    trials: dict[str, Any],
    info: dict[str, Any],
    reps: int = 2000,
) -> list[Path]:
    """Write the levels report into ``folder``; return the paths written.

    Files: ``scores.csv`` (every run's reads), ``pairs.csv``, ``reread.csv``,
    ``leaderboard.md``, ``leaderboard-readme.md``, ``experiments.md``, ``diagnostics.md``,
    ``claim.csv`` (the paper's claim per world, :mod:`~smembed.benchmarks.suite.claim`),
    ``summary.md`` and the figures of :mod:`levels_figures`.
    """
    from smembed.benchmarks.common.tables import write_csv
    from smembed.benchmarks.suite.claim import claim_table
    from smembed.benchmarks.suite.definition import SuiteError
    from smembed.benchmarks.suite.reading import level_table

    reads = level_table(results, trials, suite)
    if not reads:
        raise SuiteError(f"folder {folder} has no finished trial to report.")
    lb = build_levels(*_without_nulls(reads, trials), suite, reps)
    lb.reads = reads  # the null models' reads too: references, never learners
    flags = credit_flags(lb)
    scopes = judge_scopes(lb, flags)
    near = adjacent_levels(suite.reading.levels if suite.reading else {}, lb.primary)
    rows = [r for s in scopes for r in reread(s)]
    paths = [
        write_csv(folder / "scores.csv", reads),
        write_csv(folder / "pairs.csv", pair_rows(scopes, near) or [{"scope": ""}]),
        write_csv(folder / "reread.csv", rows or [{"scope": ""}]),
    ]
    claims = claim_table(results, trials, suite)
    paths.append(write_csv(folder / "claim.csv", claims or [{"world": ""}]))
    shown = credited(lb, flags)  # the leaderboard's IQMs, without the flagged experiments
    board_md = leaderboard(lb, scopes, flags, shown)
    texts = {
        "leaderboard.md": board_md,
        "leaderboard-readme.md": compact(lb, flags, shown),
        "experiments.md": experiments_md(lb, flags),
        "diagnostics.md": diagnostics_md(lb, scopes, rows, trials, results),
    }
    for name, text in texts.items():
        (folder / name).write_text(text + "\n")
        paths.append(folder / name)
    paths += write_figures(folder, lb, scopes, flags, (results, trials))
    summary = summary_md(lb, scopes, flags, board_md, (info, trials, rows))
    (folder / "summary.md").write_text(summary + claim_md(claims))
    return [*paths, folder / "summary.md"]


def claim_md(claims: list[dict[str, Any]]) -> str:
    """Return the summary's section on the paper's claim per world (:data:`claim.CLAIM_RULE`)."""
    from smembed.benchmarks.suite.claim import CLAIM_RULE

    if not claims:
        return ""
    lines = [
        "",
        "**The paper's claim per world** (the error falls as the policy improves; `claim.csv`):",
        "",
        "| world | measure | runs | rho < 0 / rho > 0 | median rho | sign test p | verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        med = "-" if not math.isfinite(c["median_rho"]) else f"{c['median_rho']:+.2f}"
        p = "-" if not math.isfinite(c["p"]) else f"{c['p']:.2g}"
        lines.append(
            f"| {c['world']} | `{c['measure']}` | {c['runs']} | {c['negative']} / "
            f"{c['positive']} | {med} | {p} | {c['verdict']} |"
        )
    return "\n".join([*lines, "", f"*Claim rule:* {CLAIM_RULE}", ""])


def _without_nulls(
    reads: list[dict[str, Any]], trials: Mapping[str, Any]
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Return the reads and trials without the null models' (references, not learners)."""
    return (
        [s for s in reads if s["algo"] not in NULLS],
        {k: t for k, t in trials.items() if t.get("algo") not in NULLS},
    )


def readme_section(folder: Path, link: Path | None = None) -> str:
    """Return the README's Leaderboard section of a levels-format folder.

    As :func:`benchmarks.suite.report.readme_section`: the short table
    (``leaderboard-readme.md``), the command, suite, seeds and machine.
    """
    from smembed.benchmarks.suite.definition import load_suite
    from smembed.benchmarks.suite.formatting import readme_run
    from smembed.benchmarks.suite.runner import SUITE_COPY

    suite = load_suite(folder / SUITE_COPY)
    board = (folder / "leaderboard-readme.md").read_text().strip()
    where = (folder if link is None else link).as_posix()
    partial, run = readme_run(folder)
    primary = suite.reading.primary if suite.reading else "competence"
    return (
        "## Leaderboard\n\nThe geometry suite ([docs/suite.md](docs/suite.md)): IQM geometry "
        f"(`{suite.measures[0]}`; 0 = random walk, 1 = perfect recovery) of the runs that "
        f"reached {primary}.{partial}\n\n{board}\n\n{run}; [the report]({where}/summary.md)."
    )
