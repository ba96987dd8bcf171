"""``smembed reproduce <name>``: regenerate the paper's figures and table, with seeds and spread.

Each experiment is a module ``benchmarks.experiments.<name>`` (``-`` in a name is ``_`` in the
module's) with a function
``run(config: ReproduceConfig, out: Path) -> Summary``; it writes its PNG figures and CSVs into
``out`` (``results/<name>/``) and returns what the summary says. This module adds what every
experiment shares: the ``summary.md`` (tables, figures, the claim and whether it held, the exact
command, seeds, package versions), progress, timing, and the generated text:
``smembed reproduce readme`` rebuilds the README's blocks (the main job's output, one line per
claim, the leaderboard) and the documentation's Results page (``docs/results.md``) from the files
under ``results/`` (no hand-typed numbers).
"""

from __future__ import annotations

import argparse
import csv
import importlib
import os
import platform
import re
import shlex
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

#: name -> one-line description; ``all`` runs them in this order.
EXPERIMENTS: dict[str, str] = {
    "figure1": "LSPI on GridWorld-v0: Procrustes error against policy iteration",
    "figure2": "the barrier situation: embodied Isomap 2-D/3-D against sensorimotor embedding",
    "table1": "RovingEye-v0: score and Procrustes error per method",
    "scree": "RovingEye-v0: normalised weight of the first ten components",
    "figure6": "RovingEye-v0: ground truth, gradient and ballistic embeddings",
    "beyond-grid": "beyond the paper: DQN and PPO on GridWorld-v0, trajectory-distance variants",
    "beyond-eye": "beyond the paper: SB3 agents on RovingEye-v0, trajectory-distance variants",
    "measures": "a graded measure chosen by a declared criterion over LSPI/DQN/PPO/A2C checkpoints",
    "ties": "the error over many optimal policies with random tie-breaks, per layout",
}
#: The experiments on GridWorld, which take ``--layout``.
GRID_EXPERIMENTS = ("figure1", "figure2", "beyond-grid", "measures", "ties")
#: What the README shows as the main job's output (written by :data:`MAIN_JOB_COMMAND`).
MAIN_JOB_FILE = "main-job.txt"
MAIN_JOB_COMMAND = "smembed train > results/main-job.txt"
PACKAGES = (
    "numpy", "scipy", "scikit-learn", "gymnasium", "stable-baselines3", "torch", "numba",
    "opencv-python-headless",
)  # fmt: skip


@dataclass
class ReproduceConfig:
    """What ``smembed reproduce`` runs."""

    seeds: int = 5
    """Independent seeds per configuration (0 .. seeds-1)."""
    quick: bool = False
    """Tiny budgets (for tests): the files and columns are those of a full run."""
    output: Path = Path("results")
    progress: bool = True
    """A progress bar per experiment (tqdm, on stderr)."""
    layout: str | None = None
    """Grid experiments: the world (a layout name or a file of rows) instead of their default;
    results go to ``<output>/<name>--<layout>``."""
    image: str | None = None
    """RovingEye experiments: an image file or a scikit-learn sample name (``flower.jpg``);
    None: the env's default photograph. Results go to ``<output>/<name>-<image stem>/``."""
    eval_starts: str = "region"
    """RovingEye experiments: ``region`` (uniform over the region of attraction) or
    ``gradient-reachable`` (only starts the gradient policy finishes from)."""
    jobs: int = 1
    """Trainings at once, each in its own process with one torch thread (``measures``); the
    results do not depend on it (every training is seeded and cached by its key)."""

    def __post_init__(self) -> None:
        if not isinstance(self.seeds, int) or self.seeds < 1:
            raise ValueError(f"seeds must be an int >= 1; got {self.seeds!r}.")
        if isinstance(self.jobs, bool) or not isinstance(self.jobs, int) or self.jobs < 1:
            raise ValueError(f"--jobs must be an int >= 1; got {self.jobs!r}.")
        self.output = Path(self.output)
        from smembed.envs.roving_eye import EVAL_STARTS

        if self.eval_starts not in EVAL_STARTS:
            raise ValueError(
                f"--eval-starts must be one of {list(EVAL_STARTS)}; got {self.eval_starts!r}."
            )
        if self.image is not None:
            check_image(self.image)

    def folder(self, name: str) -> Path:
        """``<output>/<name>``, or ``<output>/<name>-<image stem>[-<eval_starts>]`` off defaults."""
        suffix = "" if self.image is None else f"-{Path(self.image).stem}"
        if self.eval_starts != "region":
            suffix += f"-{self.eval_starts}"
        if self.layout is not None:  # a grid experiment on another world
            suffix += f"--{Path(self.layout).stem}"
        return self.output / f"{name}{suffix}"

    def progress_bar(self, iterable: Iterable[Any], desc: str, total: int | None = None) -> Any:
        """Wrap ``iterable`` in a tqdm bar when progress is on."""
        if not self.progress:
            return iterable
        from tqdm.auto import tqdm

        return tqdm(iterable, desc=desc, total=total, leave=False, file=sys.stderr)


@dataclass
class Summary:
    """What an experiment found, for ``summary.md`` and the README."""

    title: str
    claim: str
    """The paper's claim, in one sentence."""
    verdict: str
    """One sentence on whether it held here, computed from the numbers."""
    tables: list[str] = field(default_factory=list)
    """Markdown tables (see :func:`markdown_table`)."""
    figures: list[str] = field(default_factory=list)
    """PNG file names inside the experiment's folder."""
    notes: list[str] = field(default_factory=list)


def check_image(image: str) -> None:
    """Raise ``ValueError`` (naming ``--image``) unless ``image`` loads as a RovingEye image."""
    from smembed.envs.roving_eye import SAMPLE_IMAGES, load_image

    if not Path(image).is_file() and image not in SAMPLE_IMAGES:
        if "/" in image or Path(image).suffix:
            raise ValueError(f"--image: no file {image!r}.")
        raise ValueError(
            f"--image must be an image file or one of {list(SAMPLE_IMAGES)}; got {image!r}."
        )
    try:
        load_image(image)
    except ValueError as e:
        raise ValueError(f"--image: {e}") from e


# -- helpers for experiments ---------------------------------------------------------------------
def write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> Path:
    """Write dict rows (columns: the union of keys, in first-seen order)."""
    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _fmt_csv(row.get(k)) for k in columns})
    return path


def _fmt_csv(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(round(v, 10))
    return v


def markdown_table(
    header: Sequence[str], rows: Sequence[Sequence[Any]], digits: int = 3, align: bool = False
) -> str:
    """Render a GitHub markdown table: the one table writer of the summaries and benchmarks.

    Parameters
    ----------
    header : sequence of str
    rows : sequence of sequences
        Cells: floats get ``digits`` decimals, None is ``-``, anything else ``str``.
    digits : int, default=3
    align : bool, default=False
        Pad every column to its widest cell, so the table also reads in a terminal (the
        ``smembed bench`` tables); summaries leave it off.
    """

    def cell(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.{digits}f}"
        return str(v)

    cells = [list(header), *([cell(v) for v in row] for row in rows)]
    widths = [max(len(r[i]) for r in cells) if align else 0 for i in range(len(header))]
    lines = [
        "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) + " |" for r in cells
    ]
    rule = "|" + "|".join("-" * (w + 2) if align else "---" for w in widths) + "|"
    return "\n".join([lines[0], rule, *lines[1:]])


def mean_sd(values: Sequence[float]) -> str:
    """``mean ± sd`` (sample sd; just the mean for one value)."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return "-"
    if v.size == 1:
        return f"{v[0]:.3f}"
    return f"{v.mean():.3f} ± {v.std(ddof=1):.3f}"


def spearman(x: Sequence[float | None], y: Sequence[float | None]) -> tuple[float | None, int]:
    """Spearman's rank correlation of the pairs where both are known; None if undefined.

    The experiments' one rank correlation (``scipy.stats.spearmanr``, ties ranked by their mean).

    Returns
    -------
    rho : float or None
        None with fewer than 3 pairs or a constant side.
    n : int
        Pairs used.
    """
    from scipy.stats import spearmanr

    pairs = [(a, b) for a, b in zip(x, y, strict=True) if a is not None and b is not None]
    if len(pairs) < 3:
        return None, len(pairs)
    a, b = np.array(pairs, dtype=float).T
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        return None, len(pairs)
    return float(spearmanr(a, b).statistic), len(pairs)


# -- the harness ---------------------------------------------------------------------------------
def versions() -> dict[str, str]:
    """Versions of Python and the packages that shape the numbers."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def command_line(name: str, config: ReproduceConfig) -> str:
    """Return the exact command that regenerates ``results/<name>``."""
    parts = ["smembed", "reproduce", name, "--seeds", str(config.seeds)]
    if config.image is not None:
        parts += ["--image", config.image]
    if config.eval_starts != "region":
        parts += ["--eval-starts", config.eval_starts]
    if config.quick:
        parts.append("--quick")
    if config.output != Path("results"):
        parts += ["--output", str(config.output)]
    if config.layout is not None:
        parts += ["--layout", config.layout]
    return shlex.join(parts)


def experiment_module(name: str) -> Any:
    """Import experiment ``name``'s module (``-`` in the name is ``_`` in the module's)."""
    if name not in EXPERIMENTS:
        raise ValueError(f"name must be one of {[*EXPERIMENTS, 'all', 'readme']}; got {name!r}.")
    return importlib.import_module(f"smembed.benchmarks.experiments.{name.replace('-', '_')}")


def takes_image(name: str) -> bool:
    """Whether experiment ``name`` runs on a RovingEye image (``--image``)."""
    return bool(getattr(experiment_module(name), "TAKES_IMAGE", False))


def run_experiment(
    name: str, config: ReproduceConfig, shared: dict[Any, Any] | None = None
) -> Summary:
    """Run one experiment into :meth:`ReproduceConfig.folder` and write its ``summary.md``.

    An experiment module that names ``SHARED_WORK`` (a class taking the config) gets an
    instance as ``run``'s third argument: the one in ``shared`` for that class (made there if
    missing), so experiments run together compute what they share once; without ``shared``, a
    fresh one.
    """
    module = experiment_module(name)
    off_default = config.image is not None or config.eval_starts != "region"
    if off_default and not getattr(module, "TAKES_IMAGE", False):
        raise ValueError(
            f"--image and --eval-starts apply to the RovingEye experiments; {name} takes neither."
        )
    out = config.folder(name)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    work_cls = getattr(module, "SHARED_WORK", None)
    if work_cls is None:
        summary: Summary = module.run(config, out)
    else:
        shared = {} if shared is None else shared
        if work_cls not in shared:
            shared[work_cls] = work_cls(config)
        summary = module.run(config, out, shared[work_cls])
    elapsed = time.perf_counter() - t0
    lines = [f"### {summary.title}", "", f"*Claim (paper):* {summary.claim}", ""]
    lines += [f"**Here:** {summary.verdict}", ""]
    for table in summary.tables:
        lines += [table, ""]
    for fig in summary.figures:
        lines += [f"![{name}]({config.output.name}/{out.name}/{fig})", ""]
    lines += [f"- {note}" for note in summary.notes]
    v = ", ".join(f"{k} {val}" for k, val in versions().items())
    lines += [
        f"- Command: `{command_line(name, config)}` ({elapsed:.0f} s on {_machine()}); "
        f"seeds 0..{config.seeds - 1}.",
        f"- Versions: {v}.",
        "",
    ]
    (out / "summary.md").write_text("\n".join(lines))
    (out / "command.txt").write_text(command_line(name, config) + "\n")
    return summary


def _machine() -> str:
    return f"{os.cpu_count()} CPU cores"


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


def leaderboard_block(results: Path, relative_to: Path | None = None) -> str:
    """Return the README's leaderboard summary: ``results/suite/leaderboard.md``, once written.

    Hook for the suite's report: whatever it writes to that file (a short table) is copied into
    the README between the ``leaderboard`` markers, with a link to the folder; nothing before.
    """
    path = results / "suite" / "leaderboard.md"
    if not path.exists():
        return ""
    from smembed.benchmarks.suite.report import readme_section

    folder = results / "suite"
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
    extra = re.search(r"^first checkpoint's extra cost.*$", cold, re.M)
    if extra:
        lines += ["", f"Cold start (fresh install, empty numba cache): {extra.group(0)}."]
    return "\n".join(lines)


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


def update_readme(results: Path, readme: Path, page: Path | None = None) -> int:
    """Rebuild the README's generated blocks and the Results page; return the number of summaries.

    Blocks (between ``<!-- name:start ... -->`` and ``<!-- name:end -->``): ``main-job`` from
    ``results/main-job.txt``, ``results`` (one line per claim), ``leaderboard`` (empty until
    ``results/suite/leaderboard.md`` exists), ``performance`` (:func:`performance_block`).
    ``page`` (default ``docs/results.md`` beside the README) gets every summary in full.
    Nothing is written if a marker is missing.
    """
    text = readme.read_text()
    text = _block(text, "main-job", main_job_block(results), readme)
    text = _block(text, "results", results_lines(results, readme.parent), readme)
    text = _block(text, "leaderboard", leaderboard_block(results, readme.parent), readme)
    text = _block(text, "performance", performance_block(results), readme)
    page = readme.parent / "docs" / "results.md" if page is None else page
    readme.write_text(text)
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(results_page(results, page))
    return len(_summaries(results))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the flags of ``smembed reproduce``."""
    parser.add_argument(
        "name", nargs="+", choices=[*EXPERIMENTS, "all", "readme"],
        help="experiments (run in the order given, sharing their common work), 'all' of them, "
        "or 'readme' (rebuild README blocks, docs/results.md)",
    )  # fmt: skip
    parser.add_argument("--seeds", type=int, default=5, help="seeds per configuration (default 5)")
    parser.add_argument(
        "--jobs", type=int, default=1,
        help="trainings at once in separate processes (measures; default 1)",
    )  # fmt: skip
    parser.add_argument("--quick", action="store_true", help="tiny budgets (for tests)")
    parser.add_argument("--output", default="results", help="results folder (default results/)")
    parser.add_argument("--readme", default="README.md", help="README to update (name 'readme')")
    parser.add_argument(
        "--page", default=None,
        help="Results page to write (name 'readme'; default docs/results.md beside the README)",
    )  # fmt: skip
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.add_argument(
        "--layout",
        default=None,
        help="grid experiments: a layout name or a file of rows instead of their default world",
    )
    parser.add_argument(
        "--image", default=None,
        help="RovingEye experiments: an image file or a scikit-learn sample name (flower.jpg); "
        "results go to <output>/<name>-<image stem>/ (default: the env's photograph)",
    )  # fmt: skip
    parser.add_argument(
        "--eval-starts", default="region",
        help="RovingEye experiments: 'region' (uniform over the region of attraction, default) "
        "or 'gradient-reachable' (only starts the gradient policy finishes from)",
    )  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Run the named experiment(s); a bad flag or a missing README is a one-line error."""
    from smembed.benchmarks.cli import UsageError
    from smembed.benchmarks.train import check_writable

    names_given: list[str] = list(args.name)
    if len(names_given) > 1 and {"all", "readme"} & set(names_given):
        raise UsageError(f"name: 'all' and 'readme' stand alone; got {' '.join(names_given)}.")
    if names_given == ["readme"]:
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
    run_all = names_given == ["all"]
    try:
        check_writable("--output", args.output)
        config = ReproduceConfig(
            seeds=args.seeds, quick=args.quick, output=Path(args.output),
            progress=not args.no_progress, image=args.image, eval_starts=args.eval_starts,
            layout=args.layout, jobs=args.jobs,
        )  # fmt: skip
        names = list(EXPERIMENTS) if run_all else list(dict.fromkeys(names_given))
        if config.image is not None or config.eval_starts != "region":
            wrong = [n for n in names if not takes_image(n)]
            if run_all:  # a RovingEye world: the experiments that run on it
                names = [n for n in names if takes_image(n)]
            elif wrong:
                raise ValueError(
                    f"--image and --eval-starts apply to the RovingEye experiments "
                    f"({', '.join(n for n in EXPERIMENTS if takes_image(n))}); got "
                    f"{', '.join(wrong)}."
                )
        if config.layout is not None:
            from smembed.benchmarks.experiments._grid import resolve_layout

            resolve_layout(config.layout)  # a bad --layout fails before anything trains
            wrong = [n for n in names if n not in GRID_EXPERIMENTS]
            if run_all:
                names = [n for n in names if n in GRID_EXPERIMENTS]
            elif wrong:
                raise ValueError(
                    f"--layout applies to the grid experiments {list(GRID_EXPERIMENTS)}; "
                    f"got {' '.join(repr(n) for n in wrong)}."
                )
    except ValueError as e:
        raise UsageError(str(e)) from e
    t0 = time.perf_counter()
    shared: dict[Any, Any] = {}  # work the experiments share (``SHARED_WORK``)
    for name in names:
        t = time.perf_counter()
        summary = run_experiment(name, config, shared)
        seconds = time.perf_counter() - t
        print(f"{name}: {summary.verdict} ({seconds:.0f} s) -> {config.folder(name)}")
    print(f"done in {time.perf_counter() - t0:.0f} s; `smembed reproduce readme` updates the docs")
    return 0
