"""The ``smembed`` command line: the one part of ``benchmarks/`` that imports all the others.

Each subcommand (and each ``bench`` target) is a module that exposes ``add_arguments(parser)``
and ``run(args) -> int``, imported here by name, so this file lists everything the CLI can run.
Building the parser imports every one of these modules (for its ``add_arguments``), so each
keeps its heavy imports (torch, SB3, gymnasium, scipy, scikit-learn, OpenCV, numba, matplotlib)
inside ``run`` or the functions it calls: that is what keeps ``smembed --help`` fast; that is the
only reason for a local import in ``benchmarks/`` (numpy and the standard library are imported at
the top).

Errors: a subcommand raises :class:`~smembed.benchmarks.common.errors.UsageError` for a user's
mistake; ``main`` prints ``smembed: error: <one line>`` and returns 2 (``--debug`` shows the
traceback instead). A write the machine refused (a full disk, a read-only folder:
:class:`~smembed.benchmarks.common.errors.OutputError`, or such an ``OSError``) is one line
naming the file and exit status 1. Any other exception is a bug of ours and keeps its traceback.

Signals: every command of :data:`STOPPABLE` runs inside a stop-now scope
(:class:`~smembed.benchmarks.common.signals.StopOnSignal`), from the moment its arguments are
parsed: a SIGINT or SIGTERM during its start-up, or anywhere its own code does not handle it
(training and the suite's trial loop stop at their next step and save), ends it with one line
(``smembed: stopped by SIGTERM; <what was kept>``) and exit status 130 or 143. The commands of
:data:`WHOLE` stop as a whole: a training or a suite run inside them that a signal stopped ends
the command too, so no next seed runs and no summary of the part that ran is written.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any

from smembed.benchmarks import reproduce, train
from smembed.benchmarks.bench import checkpoint, cold, dtw, env, lspi, maze, mds, scale
from smembed.benchmarks.bench import suite as bench_suite
from smembed.benchmarks.cli import demo, readme, zoo
from smembed.benchmarks.common.errors import OutputError, UsageError
from smembed.benchmarks.common.io import is_output_error, output_error
from smembed.benchmarks.common.signals import Interrupted, StopOnSignal
from smembed.benchmarks.suite import cli as suite_cli

__all__ = ["BENCHES", "COMMANDS", "STOPPABLE", "WHOLE", "UsageError", "build_parser", "main"]

#: subcommand -> (module, one-line help)
COMMANDS: dict[str, tuple[ModuleType, str]] = {
    "train": (train, "train an agent and log its sensorimotor embedding per checkpoint"),
    "reproduce": (reproduce, "regenerate the paper's figures and table"),
    "suite": (
        suite_cli,
        "the geometry suite: experiments x algorithms x seeds on Ray, and its leaderboard",
    ),
    "demo": (demo, "render a GridWorld layout and a random rollout"),
    "zoo": (zoo, "rl-baselines3-zoo's train or enjoy, with LSPI registered"),
}

#: Commands that stop on SIGINT/SIGTERM with one line and 130/143, start-up included (``zoo``
#: hands the signals to rl-baselines3-zoo, which saves on Ctrl-C; ``demo`` is a second long).
STOPPABLE = ("train", "reproduce", "suite", "bench")
#: Of those, the commands that a stopped training or suite run inside them ends as a whole.
WHOLE = ("reproduce", "bench")

#: ``smembed bench <target>`` -> (module, one-line help)
BENCHES: dict[str, tuple[ModuleType, str]] = {
    "env": (env, "environment steps/s against FrozenLake-v1"),
    "dtw": (dtw, "all-pairs DTW against dtaidistance"),
    "mds": (mds, "classical MDS against sklearn's ClassicalMDS"),
    "lspi": (lspi, "LSPI per-iteration time against MushroomRL"),
    "suite": (bench_suite, "suite trials on 1 and 2 Ray workers: speedup"),
    "cold": (cold, "first-checkpoint cost of a fresh install (numba)"),
    "scale": (scale, "landmark MDS at 100,000 starts beside the full method"),
    "checkpoint": (checkpoint, "a checkpoint's stages beside their limits; its training share"),
    "maze": (maze, "PointMaze measurement rollouts against plain stepping (the maze extra)"),
}


def build_parser() -> argparse.ArgumentParser:
    """Build the parser with every subcommand and bench target."""
    parser = argparse.ArgumentParser(
        prog="smembed",
        description="Sensorimotor embedding benchmark suite: how much geometry does a policy know?",
    )
    sub = _add_modules(parser, "command", "COMMAND", COMMANDS)
    bench = sub.add_parser("bench", help="performance benchmarks against peer libraries")
    _add_modules(bench, "target", "TARGET", BENCHES)
    return parser


def _add_modules(
    parser: argparse.ArgumentParser, dest: str, metavar: str, table: dict[str, tuple[Any, str]]
) -> Any:
    """Add one sub-parser per module of ``table`` (its flags, ``--debug``); return the group."""
    sub = parser.add_subparsers(dest=dest, metavar=metavar)
    sub.required = True
    for name, (module, help_) in table.items():
        p = sub.add_parser(name, help=help_, description=help_)
        module.add_arguments(p)
        p.add_argument(
            "--debug", action="store_true", help="show the traceback of an error, not one line"
        )
        p.set_defaults(_module=module)
    return sub


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``smembed`` console script."""
    args = build_parser().parse_args(argv)
    module = args._module
    if module is reproduce and list(args.name) == ["readme"]:
        module = readme  # the README reads every part's results, so it lives with the CLI
    command = args.command
    scope: Any = contextlib.nullcontext()
    if command in STOPPABLE:
        scope = StopOnSignal("stopping", "already stopping", raises=True, whole=command in WHOLE)
    try:
        with scope:
            return int(module.run(args) or 0)
    except UsageError as e:
        if args.debug:
            raise
        _say(f"smembed: error: {e}")
        return 2
    except Interrupted as e:
        if args.debug:
            raise
        _say(f"smembed: {e.line()}")
        return e.exit_code
    except BrokenPipeError:  # `smembed suite list | head`: the reader left, not an error of ours
        if args.debug:
            raise
        _quiet_stdout()
        return 1
    except (OutputError, OSError) as e:
        if args.debug or not (isinstance(e, OutputError) or is_output_error(e)):
            raise
        _say(f"smembed: error: {e if isinstance(e, OutputError) else output_error(e)}")
        return 1


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so that flushing it at exit raises nothing more.

    What the Python documentation advises for SIGPIPE (the ``signal`` module's note on it).
    """
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def _say(line: str) -> None:
    """Print one line on stderr (the message's own line breaks become spaces)."""
    print(" ".join(line.split()), file=sys.stderr, flush=True)


if __name__ == "__main__":
    sys.exit(main())
