"""``smembed reproduce <name>``: regenerate the paper's figures and table, with seeds and spread.

Each experiment is a folder ``benchmarks/reproduce/<name>/`` (``-`` in a name is ``_`` in the
folder's), laid out as bsuite lays out an experiment: ``run.py`` (what it runs and collects:
``run(config: ReproduceConfig, out: Path) -> Summary``, :mod:`.config`, which writes its CSVs and
PNG figures into ``out``, ``results/<name>/``), ``analysis.py`` (the claim, what is declared
before any run, the verdict, the tables and notes of the summary) and ``figures.py`` (the
figures); its ``__init__.py`` holds the experiment's documentation and re-exports ``run``,
``CLAIM`` and what other code imports. ``analysis.py`` imports neither of the other two,
``figures.py`` may import ``analysis.py``, and ``run.py`` imports both, ``figures.py`` inside
``run`` (it needs matplotlib). This module adds what every experiment shares: the ``summary.md``
(tables, figures, the claim and whether it held, the exact command, seeds, package versions),
progress and timing. ``smembed reproduce readme`` (the README's generated blocks) lives in
:mod:`smembed.benchmarks.cli.readme`, since it also reads the suite's and the benches' results.

An experiment is imported when it runs, not when the parser is built, so that ``smembed --help``
pays for none of them; :data:`EXPERIMENTS` names every one of them, so nothing the CLI can run is
hidden.

An experiment's outputs are one write (:func:`~smembed.benchmarks.common.io.replacing_outputs`):
its folder keeps the previous complete results until the new ones, ``summary.md`` last, are all
written. A SIGINT or SIGTERM stops it as a whole (its trainings stop at their next step and the
experiment ends there: no further seed runs), and an experiment that is stopped, or whose disk
is full, writes nothing: what it had written is deleted and the previous results come back.
Nothing is kept aside: the part that ran is not a result (fewer seeds, fewer iterations, and
its verdict would read as a different finding), and an experiment's reusable work is its
``cache/`` folder (``measures``' trainings, each whole), which stays.
"""

from __future__ import annotations

import argparse
import importlib
import shlex
import time
from pathlib import Path
from typing import Any

from smembed.benchmarks.common.errors import UsageError
from smembed.benchmarks.common.io import replacing_outputs, write_text_atomic
from smembed.benchmarks.common.machine import machine, versions
from smembed.benchmarks.common.signals import Interrupted, StopOnSignal
from smembed.benchmarks.reproduce.config import ReproduceConfig, Summary, check_image

__all__ = ["EXPERIMENTS", "ReproduceConfig", "Summary", "check_image", "run_experiment"]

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
    "beyond-maze": "beyond the paper: PointMaze (the maze extra; --layout umaze, medium or a "
    "file), oracle, walk, SAC/TD3/PPO",
}
#: The experiments on GridWorld, which take ``--layout`` (``all --layout`` runs these).
GRID_EXPERIMENTS = ("figure1", "figure2", "beyond-grid", "measures", "ties")
#: The experiments on PointMaze, whose ``--layout`` is ``umaze``, ``medium`` or a file of rows.
MAZE_EXPERIMENTS = ("beyond-maze",)
#: What an experiment keeps in its folder across runs, stopped ones too (whole by construction).
KEPT = ("cache",)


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
    return importlib.import_module(f"{__name__}.{name.replace('-', '_')}")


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
    # stopped as a whole (no further seed trains), into a folder that keeps its previous
    # results until these are all written (the module docstring)
    stop = StopOnSignal("stopping", "already stopping; the previous results come back", whole=True)
    with stop, replacing_outputs(out, keep=lambda n: n in KEPT):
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
        write_text_atomic(out / "command.txt", command_line(name, config) + "\n")
        write_text_atomic(out / "summary.md", _summary_text(name, config, summary, elapsed))
    return summary


def _summary_text(name: str, config: ReproduceConfig, summary: Summary, elapsed: float) -> str:
    """``summary.md`` of a finished experiment: claim, verdict, tables, figures, command."""
    out = config.folder(name)
    lines = [f"### {summary.title}", "", f"*Claim (paper):* {summary.claim}", ""]
    lines += [f"**Here:** {summary.verdict}", ""]
    for table in summary.tables:
        lines += [table, ""]
    for fig in summary.figures:
        lines += [f"![{name}]({config.output.name}/{out.name}/{fig})", ""]
    lines += [f"- {note}" for note in summary.notes]
    v = ", ".join(f"{k} {val}" for k, val in versions().items())
    lines += [
        f"- Command: `{command_line(name, config)}` ({elapsed:.0f} s on {machine(model=False)}); "
        f"seeds 0..{config.seeds - 1}.",
        f"- Versions: {v}.",
        "",
    ]
    return "\n".join(lines)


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
        help="grid experiments: a layout name or a file of rows instead of their default world; "
        "beyond-maze: umaze (default), medium or a file of rows (# wall, . free, G goal)",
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


def _check_layout(layout: str, names: list[str], run_all: bool) -> None:
    """Raise ``ValueError`` (naming ``--layout``) unless every experiment named takes it."""
    takes = (*GRID_EXPERIMENTS, *MAZE_EXPERIMENTS)
    wrong = [n for n in names if n not in takes]
    if wrong and not run_all:
        raise ValueError(
            f"--layout applies to the grid experiments {list(GRID_EXPERIMENTS)} and to "
            f"{list(MAZE_EXPERIMENTS)}; got {' '.join(repr(n) for n in wrong)}."
        )
    if run_all or any(n in GRID_EXPERIMENTS for n in names):
        from smembed.benchmarks.reproduce._grid import resolve_layout

        resolve_layout(layout)
    if not run_all and any(n in MAZE_EXPERIMENTS for n in names):
        from smembed.benchmarks.reproduce._maze import resolve_maze

        resolve_maze(layout)


def run(args: argparse.Namespace) -> int:
    """Run the named experiment(s); a bad flag or a missing README is a one-line error."""
    from smembed.benchmarks.train import check_writable

    names_given: list[str] = list(args.name)
    if len(names_given) > 1 and {"all", "readme"} & set(names_given):
        raise UsageError(f"name: 'all' and 'readme' stand alone; got {' '.join(names_given)}.")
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
            _check_layout(config.layout, names, run_all)  # before anything trains
            if run_all:
                names = [n for n in names if n in GRID_EXPERIMENTS]
    except ValueError as e:
        raise UsageError(str(e)) from e
    t0 = time.perf_counter()
    shared: dict[Any, Any] = {}  # work the experiments share (``SHARED_WORK``)
    for i, name in enumerate(names):
        t = time.perf_counter()
        try:
            summary = run_experiment(name, config, shared)
        except Interrupted as e:
            e.notes.append(_stopped_note(names, i, config))
            raise
        seconds = time.perf_counter() - t
        print(f"{name}: {summary.verdict} ({seconds:.0f} s) -> {config.folder(name)}")
    print(f"done in {time.perf_counter() - t0:.0f} s; `smembed reproduce readme` updates the docs")
    return 0


def _stopped_note(names: list[str], i: int, config: ReproduceConfig) -> str:
    """Say what a signal during experiment ``names[i]`` left: the finished ones, the rest."""
    name = names[i]
    note = f"reproduce {name} wrote nothing ({config.folder(name)} holds its previous results)"
    if i:
        note += f"; finished: {', '.join(names[:i])}"
    if names[i + 1 :]:
        note += f"; not run: {', '.join(names[i + 1 :])}"
    return note
