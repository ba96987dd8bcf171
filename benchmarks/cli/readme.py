"""``smembed reproduce readme``: the README's generated blocks and ``docs/results.md``.

Built from the files under ``results/`` (no hand-typed numbers): the main job's output, one line
per claim of each reproduction's ``summary.md``, the suite's leaderboard and the performance
tables of ``results/bench/``. It reads what ``reproduce``, ``suite`` and ``bench`` wrote, so it
lives with the CLI, the one part that may import them all.
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

from smembed.benchmarks.common.errors import UsageError
from smembed.benchmarks.reproduce import EXPERIMENTS

#: What the README shows as the main job's output (written by :data:`MAIN_JOB_COMMAND`).
MAIN_JOB_FILE = "main-job.txt"


MAIN_JOB_COMMAND = "smembed train > results/main-job.txt"


def _block(text: str, name: str, body: str, path: Path) -> str:
    """Replace what lies between the ``<!-- name:start ... -->`` and ``<!-- name:end -->`` lines."""
    start = re.search(rf"<!-- {re.escape(name)}:start[^>]*-->", text)
    end = text.find(f"<!-- {name}:end -->")
    if start is None or end < start.end():
        raise ValueError(
            f"{path} has no {name} markers ('<!-- {name}:start ... -->' ... '<!-- {name}:end -->')."
        )
    inner = f"\n\n{body}\n\n" if body else "\n"
    return text[: start.end()] + inner + text[end:]


def _summaries(results: Path) -> dict[str, str]:
    """Return ``folder -> summary.md text`` of the experiments that have one, in order."""
    out = {}
    for name in EXPERIMENTS:
        # ``<name>--<layout>``, ``<name>-<image>``: the same experiment on another world, after it.
        others = [f for f in sorted(results.glob(f"{name}-*")) if f.name not in EXPERIMENTS]
        for folder in [results / name, *others]:
            path = folder / "summary.md"
            if path.exists():
                out[folder.name] = path.read_text().strip()
    return out


def verdict_lead(summary: str) -> str:
    """Return the first sentence of a summary's verdict (the README gives one line per claim).

    The whole sentence, not a cut of it: a verdict's qualifications ("held ..., but not steadily";
    "held for one variant; not for the other") follow its first word. The rest of the verdict, with
    its tables, is in the summary.
    """
    match = re.search(r"^\*\*Here:\*\* (.+)$", summary, re.M)
    if match is None:
        return "no verdict in the summary"
    sentence = re.split(r"\.\s+(?=[A-Z])", match.group(1).strip(), maxsplit=1)[0]
    return sentence.strip().rstrip(".")


def results_lines(results: Path, relative_to: Path) -> str:
    """One markdown line per reproduced claim (title, verdict lead, link to its summary).

    The same experiments on held-out worlds (``<name>--<layout>``, ``<name>-<image>``) share
    one line of links after them: their verdicts are on the Results page, in full.
    """
    lines, others = [], []
    for name, text in _summaries(results).items():
        link = Path(os.path.relpath(results / name / "summary.md", relative_to)).as_posix()
        if name not in EXPERIMENTS:
            base = max((e for e in EXPERIMENTS if name.startswith(e)), key=len)
            others.append(f"[{base} on {name[len(base) :].lstrip('-')}]({link})")
            continue
        title = re.search(r"^### (.+)$", text, re.M)
        lines.append(
            f"- **{title.group(1) if title else name}**: {verdict_lead(text)} ([summary]({link}))"
        )
    if others:
        lines.append(f"- **The same on held-out worlds**: {', '.join(others)}")
    return "\n".join(lines) if lines else "_No results yet: run `smembed reproduce all`._"


def main_job_block(results: Path) -> str:
    """Return what the main job printed (``results/main-job.txt``) as a text block."""
    path = results / MAIN_JOB_FILE
    if not path.exists():
        return f"_Not recorded: run `{MAIN_JOB_COMMAND}`._"
    return f"```text\n{path.read_text().rstrip()}\n```"


#: The suite run whose ``example.md`` is the worked example of ``docs/suite.md``'s competence
#: format section.
EXAMPLE_FOLDER = "suite-v2"
#: The site's leaderboard page, beside the Results page (``docs/leaderboard.md``).
LEADERBOARD_PAGE = "leaderboard.md"


def suite_folders(results: Path) -> list[Path]:
    """Suite run folders under ``results``, the newest suite first.

    ``suite-v<N>`` by falling N, then ``suite`` (the geometry-v0 run): a newly committed
    ``results/suite-v3`` is the README's and the site's leaderboard without an edit here.
    """
    numbered = [p for p in results.glob("suite-v*") if p.name[len("suite-v") :].isdigit()]
    numbered.sort(key=lambda p: -int(p.name[len("suite-v") :]))
    return [*numbered, results / "suite"]


def newest_suite(results: Path) -> Path | None:
    """Return the newest suite run folder that has a report (``leaderboard.md``), or None."""
    return next((f for f in suite_folders(results) if (f / "leaderboard.md").exists()), None)


def leaderboard_block(results: Path, relative_to: Path | None = None) -> str:
    """Return the README's leaderboard summary: the newest suite run's ``leaderboard.md``.

    Hook for the suite's report: whatever it writes to that file (a short table) is copied into
    the README between the ``leaderboard`` markers, with a link to the folder; nothing before.
    The folder is :func:`newest_suite` under ``results``.
    """
    folder = newest_suite(results)
    if folder is None:
        return ""
    from smembed.benchmarks.suite.report import readme_section

    link = Path(os.path.relpath(folder, relative_to)) if relative_to is not None else folder
    return readme_section(folder, link)


#: The benchmark outputs the README's performance block is cut from (``results/bench/``).
PERFORMANCE_FILES = {"scale": "scale.txt", "cold": "cold.txt"}


def _table_rows(text: str) -> list[dict[str, str]]:
    """Every row of every markdown table in ``text``, as ``header -> cell``."""
    rows: list[dict[str, str]] = []
    header: list[str] | None = None
    for line in text.splitlines():
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
        elif not set("".join(cells)) <= set("-: "):
            rows.append(dict(zip(header, cells, strict=False)))
    return rows


def performance_block(results: Path) -> str:
    """Return the README's performance lines, cut from what ``smembed bench scale|cold`` printed.

    Every figure is copied from ``results/bench/scale.txt`` and ``cold.txt`` (their first line
    is the command, their second the machine); nothing is measured or rounded here.
    """
    bench = results / "bench"
    paths = {k: bench / f for k, f in PERFORMANCE_FILES.items()}
    if not all(p.exists() for p in paths.values()):
        return "_Not recorded: run `smembed bench scale` and `smembed bench cold` (docs/scale.md)._"
    scale, cold = paths["scale"].read_text(), paths["cold"].read_text()
    machine = re.search(r"^machine: ([^;]+)", scale, re.M)
    lines = [
        f"`smembed bench scale` and `smembed bench cold` on {machine.group(1) if machine else '?'}"
        " ([the full tables](docs/scale.md#benchmarks)):",
        "",
        "| case | starts | end to end s | peak GiB | under target |",
        "|------|--------|--------------|----------|--------------|",
    ]
    for row in _table_rows(scale):
        if "total" in row and "case" in row:
            lines.append(
                f"| {row['case']}, L = {row['L']} | {row['n']} | {row['total']} | "
                f"{row['peak GiB']} | {row['under target']} |"
            )
    targets = re.search(r"^targets: (.+)$", scale, re.M)
    if targets:
        lines += ["", f"Targets: {targets.group(1)}."]
    full = re.search(r"full method \(all pairs \+ classical MDS\): error ([0-9.]+)", scale)
    default = next((r for r in _table_rows(scale) if "(default)" in r.get("L", "")), None)
    if full and default:
        lines += [
            "",
            f"Accuracy at 2,000 starts: landmark error {default['landmark error']} at the default "
            f"L ({default['L'].split()[0]}), full method {full.group(1)}; within 0.02: "
            f"{default['within 0.02']}.",
        ]
    worlds = re.search(r"^within 0\.02 at every seed: (\d+) of (\d+) worlds$", scale, re.M)
    if worlds:
        off = [r for r in _table_rows(scale) if "world" in r and r.get("within 0.02") == "NO"]
        lines += [
            "",
            f"Landmark MDS against the full method on made-up worlds (3 seeds of the landmark "
            f"draw each): within 0.02 at every seed on {worlds.group(1)} of {worlds.group(2)}"
            + (
                "; not on "
                + ", ".join(f"{r['world']} (lambda2/lambda3 {r['lambda2/lambda3']})" for r in off)
                if off
                else ""
            )
            + ".",
        ]
    extra = re.search(r"^first checkpoint's extra cost.*$", cold, re.M)
    if extra:
        lines += ["", f"Cold start (fresh install, empty numba cache): {extra.group(0)}."]
    checkpoint = bench / "checkpoint.txt"
    if checkpoint.exists():
        lines += ["", *checkpoint_lines(checkpoint.read_text())]
    return "\n".join(lines)


def checkpoint_lines(text: str) -> list[str]:
    """Return the README's line on ``smembed bench checkpoint``'s output, cell for cell."""
    wholes = []
    env = None
    for line in text.splitlines():
        heading = re.match(r"^(\S+): one checkpoint of", line)
        if heading:
            env = heading.group(1)
        if env and line.startswith("| **whole checkpoint, no figures**"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            wholes.append(f"{env.split('-')[0]} {cells[1]} ms ({cells[3]}x limit)")
    parts = ["[Checkpoint bench](results/bench/checkpoint.txt): " + ", ".join(wholes)]
    training = [r for r in _table_rows(text) if "overhead" in r]
    if training:
        shares = ", ".join(f"{r['overhead']}" for r in training)
        own = ", ".join(r["in-run share"] for r in training if "in-run share" in r)
        own = f"in-run {own}; " if own else ""
        parts.append(f"share of PPO training {shares} ({own}target 10%)")
    figures = re.search(r"--no-figures [0-9.]+ s, ratio ([0-9.]+)", text)
    if figures:
        parts.append(f"figures {figures.group(1)}x `--no-figures`")
    return ["; ".join(parts) + "."]


def results_page(results: Path, page: Path) -> str:
    """Return the documentation's Results page: every ``summary.md`` in full."""
    parts = [
        "# Reproduction results",
        "",
        "<!-- generated by `smembed reproduce readme` from results/*/summary.md; do not edit -->",
        "",
        "Each section is `results/<name>/summary.md`, written by `smembed reproduce <name>`: the "
        "paper's claim, whether it held here (computed from the run), the tables and figures, "
        "the exact command, seeds and package versions.",
    ]
    prefix = Path(os.path.relpath(results, page.parent)).as_posix()
    for name, text in _summaries(results).items():
        text = re.sub(r"^### ", "## ", text, flags=re.M)
        text = text.replace(f"]({results.name}/{name}/", f"]({prefix}/{name}/")
        parts += ["", text]
    if len(parts) == 5:
        parts += ["", "_No results yet: run `smembed reproduce all`._"]
    return "\n".join(parts) + "\n"


def leaderboard_page(results: Path, page: Path) -> str:
    """Return the site's Leaderboard page: the newest suite run's report, tables and figures.

    :func:`newest_suite`'s ``summary.md`` (the verdicts, the leaderboard, the pairs and the
    figures), ``experiments.md`` (per experiment) and, in the levels format,
    ``diagnostics.md``, their figures linked where the run folder is
    (``../results/<folder>/<figure>.png``, which ``docs/hooks.py`` points at the site's copy).
    """
    folder = newest_suite(results)
    head = ["---", "hide: [navigation, toc]", "---", "", "# Leaderboard", "",
            "<!-- generated by `smembed reproduce readme` from the newest results/suite*/ "
            "report; do not edit -->", "", '<div id="wide-page"></div>', ""]  # fmt: skip
    if folder is None:
        return "\n".join([*head, "_No suite run yet: run `smembed suite run`._", ""])
    where = Path(os.path.relpath(folder, page.parent)).as_posix()
    parts = [
        *head,
        f"The geometry suite's newest committed run, `{results.name}/{folder.name}/`, as its "
        "report wrote it (`smembed suite report`): the verdicts, the leaderboard, the pairs and "
        "the figures, then every experiment's table. How to read it: "
        f"[The geometry suite](suite.md#{_reading_anchor(folder)}). A click on a figure shows "
        "it at its full size.",
    ]
    for name, title in (
        ("summary.md", None),
        ("leaderboard.md", "Leaderboard"),
        ("experiments.md", "Per experiment"),
        ("diagnostics.md", None),
    ):
        path = folder / name
        if not path.exists() or (name == "leaderboard.md" and (folder / "summary.md").exists()):
            continue  # the summary holds the leaderboard
        text = re.sub(r"^#(#+) ", r"\1 ", path.read_text().strip(), flags=re.M)
        # each figure links to its own file: a click shows it at 100 %
        text = re.sub(r"!\[([^]]*)\]\(([\w.-]+\.png)\)", rf"[![\1]({where}/\2)]({where}/\2)", text)
        parts += ["", f"## {title}", "", text] if title else ["", text]
    return "\n".join(parts) + "\n"


def _reading_anchor(folder: Path) -> str:
    """Return the anchor of ``docs/suite.md``'s section on this folder's report (its format)."""
    from smembed.benchmarks.suite.definition import SuiteError, load_suite

    try:
        levels = load_suite(folder / "suite.yml").levels_format
    except SuiteError:  # no suite file (an old folder): the first report's section
        levels = False
    return "reading-the-levels-report" if levels else "reading-the-report"


def suite_example_block(results: Path) -> str:
    """Return ``docs/suite.md``'s worked example: ``results/suite-v2/example.md``, once written."""
    path = results / EXAMPLE_FOLDER / "example.md"
    if not path.exists():
        return (
            f"_The worked example is cut from `results/{EXAMPLE_FOLDER}/example.md` (written by "
            f"`smembed suite report results/{EXAMPLE_FOLDER}`) by `smembed reproduce readme` "
            "once that run is committed._"
        )
    return path.read_text().strip()


def update_readme(results: Path, readme: Path, page: Path | None = None) -> int:
    """Rebuild the README's generated blocks and the Results page; return the number of summaries.

    Blocks (between ``<!-- name:start ... -->`` and ``<!-- name:end -->``): ``main-job`` from
    ``results/main-job.txt``, ``results`` (one line per claim), ``leaderboard`` (empty until
    a suite run's ``leaderboard.md`` exists), ``performance`` (:func:`performance_block`), and
    ``suite-example`` in ``suite.md`` beside the page (:func:`suite_example_block`).
    ``page`` (default ``docs/results.md`` beside the README) gets every summary in full, and
    ``leaderboard.md`` beside it the newest suite run's report (:func:`leaderboard_page`).
    Nothing is written if a marker is missing.
    """
    text = readme.read_text()
    text = _block(text, "main-job", main_job_block(results), readme)
    text = _block(text, "results", results_lines(results, readme.parent), readme)
    text = _block(text, "leaderboard", leaderboard_block(results, readme.parent), readme)
    text = _block(text, "performance", performance_block(results), readme)
    page = readme.parent / "docs" / "results.md" if page is None else page
    board_page = page.parent / LEADERBOARD_PAGE
    suite_page = page.parent / "suite.md"
    if suite_page.exists():  # the worked example of the suite's page
        doc = _block(suite_page.read_text(), "suite-example", suite_example_block(results),
                     suite_page)  # fmt: skip
        suite_page.write_text(doc)
    readme.write_text(text)
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(results_page(results, page))
    board_page.write_text(leaderboard_page(results, board_page))
    return len(_summaries(results))


def run(args: argparse.Namespace) -> int:
    """``smembed reproduce readme``: rebuild the README's blocks and its Results page."""
    if not Path(args.readme).is_file():
        raise UsageError(
            f"--readme must be the project's README.md (run in a checkout or pass --readme); "
            f"got {args.readme!r}, which is not a file."
        )
    page = None if args.page is None else Path(args.page)
    try:
        n = update_readme(Path(args.output), Path(args.readme), page)
    except ValueError as e:
        raise UsageError(str(e)) from e
    print(f"{args.readme} and its Results page rebuilt from {n} summaries in {args.output}/")
    return 0
