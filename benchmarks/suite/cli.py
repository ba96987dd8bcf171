"""``smembed suite list|run|add|report``: the geometry suite from the command line (docs/suite.md).

``add`` puts learners beside a finished run's, into a new folder
(:mod:`~smembed.benchmarks.suite.add`): the run added to is only read.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from smembed.benchmarks.suite.definition import Suite


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``list``, ``run``, ``add`` and ``report`` subcommands."""
    sub = parser.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True
    ls = sub.add_parser("list", help="print the suite's experiments")
    ls.add_argument(
        "--suite",
        default=None,
        help="a suite YAML file or a shipped suite's name, e.g. geometry-v3 (default: the newest)",
    )

    run = sub.add_parser("run", help="run the suite's trials on Ray")
    a = run.add_argument
    a(
        "--suite",
        default=None,
        help=(
            "a suite YAML file or a shipped suite's name, e.g. geometry-v3 (default: the newest "
            "shipped geometry-v*.yml)"
        ),
    )
    a("--algos", nargs="+", default=None, help="learners (default: the suite's)")
    a("--experiments", nargs="+", default=None, help="experiment ids (default: all)")
    a("--seeds", type=int, default=None, help="seeds 0..N-1 (default: the suite's)")
    a("--quick", action="store_true", help="the suite's quick selection, smaller budgets")
    a("--address", default=None, help="an existing Ray cluster (default: Ray on this machine)")
    a("--max-concurrent", type=int, default=None, help="trials at once (default: CPUs)")
    a("--resume", action="store_true", help="finish the missing trials of -o DIR")
    a("--retries", type=int, default=1, help="Ray retries of a trial that raises (default 1)")
    a("--storage", default=None, help="also mirror DIR here (a path or s3://, gs://, ... URI)")
    a("-o", "--output", default="results/suite", help="output folder (default: results/suite)")
    a("--no-report", action="store_true", help="do not write the report after the run")
    a("--no-progress", action="store_true", help="no progress lines")
    _add_arguments(sub)

    rep = sub.add_parser("report", help="leaderboard, tables and figures of a run folder")
    rep.add_argument("folder", nargs="?", default="results/suite", help="a run folder")
    rep.add_argument("--reps", type=int, default=2000, help="bootstrap resamples (default 2000)")


def _add_arguments(sub: Any) -> None:
    """Add the ``add`` subcommand: learners beside a finished run's, into a new folder."""
    add = sub.add_parser("add", help="add learners to a finished run, into a new folder")
    a = add.add_argument
    a("--from", dest="source", required=True, help="the finished run folder (only read)")
    a("-o", "--output", required=True, help="the new folder (a copy of --from, plus the trials)")
    a("--algos", nargs="+", required=True, help="plug-ins (package.module:Class) or registry names")
    a("--name", nargs="+", default=None, help="each learner's name in the tables")
    a("--family", default=None, help="a plug-in's budget: that of this family of the suite")
    a("--budget", type=int, default=None, help="a plug-in's own budget on every experiment")
    a("--suite", default=None, help="the suite file to run (default: --from's suite.yml)")
    a("--experiments", nargs="+", default=None, help="of --from's (default: all of them)")
    a("--seeds", type=int, default=None, help="seeds 0..N-1 (default: --from's)")
    a("--address", default=None, help="an existing Ray cluster (default: Ray on this machine)")
    a("--max-concurrent", type=int, default=None, help="trials at once (default: CPUs)")
    a("--resume", action="store_true", help="finish the missing trials of -o DIR")
    a("--retries", type=int, default=1, help="Ray retries of a trial that raises (default 1)")
    a("--storage", default=None, help="also mirror DIR here (a path or s3://, gs://, ... URI)")
    a("--no-report", action="store_true", help="do not write the report after the run")
    a("--no-progress", action="store_true", help="no progress lines")


def run(args: argparse.Namespace) -> int:
    """Dispatch ``list``, ``run``, ``add`` or ``report``; bad input exits with one line."""
    from smembed.benchmarks.common.errors import UsageError
    from smembed.benchmarks.suite.definition import SuiteError, load_suite
    from smembed.benchmarks.suite.plan import check_names

    try:
        if args.action == "list":
            suite = load_suite(args.suite)
            check_names(suite)
            print(describe(suite))
            return 0
        if args.action == "report":
            return _report(Path(args.folder), args.reps)
        if args.action == "add":
            return _add(args)
        return _run(args, load_suite(args.suite))
    except SuiteError as e:
        raise UsageError(f"suite {args.action}: {e}") from e


def _report(folder: Path, reps: int) -> int:
    """Write the report; a signal or a refused write leaves the previous report whole."""
    from smembed.benchmarks.common.io import Interrupted, is_output_error, output_error
    from smembed.benchmarks.suite.report import write_report

    again = f"the run's tables in {folder} are complete; write the report with: " + shlex.join(
        ["smembed", "suite", "report", str(folder)]
    )
    try:
        paths = write_report(folder, reps=reps)
    except Interrupted as e:
        e.notes.append(f"the report was not written (its previous files are as they were); {again}")
        raise
    except OSError as e:
        if not is_output_error(e):
            raise
        raise output_error(
            e, f"the report was not written (its previous files are as they were); {again}"
        ) from e
    print(f"report: {', '.join(str(p) for p in paths)}")
    return 0


def _add(args: argparse.Namespace) -> int:
    from smembed.benchmarks.suite import add

    config = add.prepare(
        add.AddConfig(
            source=Path(args.source), output=Path(args.output), algorithms=args.algos,
            names=args.name, family=args.family, budget=args.budget, suite=args.suite,
            experiments=args.experiments, seeds=args.seeds, resume=args.resume,
            address=args.address, max_concurrent=args.max_concurrent, retries=args.retries,
            storage=args.storage, progress=not args.no_progress,
        )
    )  # fmt: skip
    return _execute(args, config)


def _run(args: argparse.Namespace, suite: object) -> int:
    from smembed.benchmarks.suite.runner import RunConfig

    config = RunConfig(
        suite=suite,  # type: ignore[arg-type]
        output=Path(args.output),
        experiments=args.experiments,
        algorithms=args.algos,
        seeds=args.seeds,
        quick=args.quick,
        address=args.address,
        max_concurrent=args.max_concurrent,
        resume=args.resume,
        retries=args.retries,
        storage=args.storage,
        progress=not args.no_progress,
    )
    return _execute(args, config)


def _execute(args: argparse.Namespace, config: Any) -> int:
    """Run ``config``'s trials, then the report (``suite run`` and ``suite add``)."""
    from smembed.benchmarks.suite.runner import mirror_to_storage, resume_command, run_suite

    result = run_suite(config)
    if result["signal"] is not None:  # SIGINT or SIGTERM: the tables are written, Ray is down
        import signal
        import sys

        done = sum(t["status"] in ("done", "skipped") for t in result["trials"].values())
        name = signal.Signals(result["signal"]).name
        print(
            f"smembed: stopped by {name}: {done} of {result['planned']} trials finished and kept "
            f"in {result['output']}; {len(result['dropped'])} in flight dropped (they run "
            "again).\n"
            f"resume with: {resume_command(config)}",
            file=sys.stderr,
            flush=True,
        )
        return 128 + int(result["signal"])
    n_failed = len(result["failed"])
    print(
        f"{len(result['ran'])} trials run in {result['wall_time']:.0f} s "
        f"({n_failed} failed) -> {result['output']}"
    )
    if not args.no_report:
        stopped = report_after_run(Path(args.output))
        if stopped is not None:
            return stopped
        mirror_to_storage(config, config.output)  # the report too
    return 1 if n_failed else 0


def report_after_run(folder: Path, reps: int = 2000) -> int | None:
    """Write the report of a finished run; on SIGINT or SIGTERM stop with one line.

    The run's tables are complete (written after every trial) and the report is derived from
    them, so a signal here loses nothing: it ends the report (its previous files stay as they
    were) with the command that writes it again, and exit status 128 + the signal (130, 143).
    Returns None when the report is written.
    """
    import sys

    from smembed.benchmarks.common.signals import Interrupted, StopOnSignal

    try:
        with StopOnSignal("stopping", "already stopping", raises=True):
            _report(folder, reps)
    except Interrupted as e:
        command = shlex.join(["smembed", "suite", "report", str(folder)])
        print(
            f"stopped by {e.name} while writing the report; the run's tables in {folder} are "
            f"complete. Write the report with: {command}",
            file=sys.stderr,
            flush=True,
        )
        return e.exit_code
    return None


def describe(suite: Suite) -> str:
    """Return the text ``smembed suite list`` prints (the suite's experiments, learners, quick)."""
    from smembed.benchmarks.common.tables import markdown_table

    rows = []
    for e in suite.experiments.values():
        kw = ", ".join(f"{k}={v}" for k, v in e.env_kwargs.items()) or "-"
        budget = ", ".join(f"{k} {v:,}" for k, v in e.budget.items())
        skip = ", ".join(e.skip) or "-"
        starts = "all" if e.starts is None else str(e.starts)
        quality = e.quality if e.competence is None else f"{e.quality} >= {e.competence:g}"
        rows.append([e.id, e.env, kw, starts, quality, budget, skip])
    plugins = "".join(
        f"\nplug-in {n}: {c}, family {suite.family(n)}" for n, c in suite.learners.items()
    )
    head = (
        f"{suite.tag} ({suite.path})\n"
        f"learners: {', '.join(suite.algorithms)}; references: {', '.join(suite.references)}"
        + (f" ({suite.band} optimal policies per experiment and seed)" if suite.band else "")
        + plugins
        + "\n"
        f"seeds: {suite.seeds}; checkpoints: {suite.checkpoints} + start + end; "
        f"measures: {', '.join(suite.measures)}\n"
        f"--quick: {', '.join(suite.quick_experiments)} x {', '.join(suite.quick_algorithms)}, "
        f"{suite.quick_seeds} seeds, budgets x {suite.quick_budget_scale:g}\n\n"
    )
    table = markdown_table(
        ["experiment", "env", "env kwargs", "starts", "quality (competence)", "budget", "skipped"],
        rows,
    )
    return head + table
