"""The ``smembed`` command line.

Each subcommand (and each ``bench`` target) lives in its own module that exposes
``add_arguments(parser)`` and ``run(args) -> int``. Building the parser imports every one of
these modules (for its ``add_arguments``), so each keeps its heavy imports (torch, SB3, gymnasium,
scipy, scikit-learn, OpenCV, numba, matplotlib) inside ``run`` or the functions it calls: that
is what keeps ``smembed --help`` fast and a missing optional dependency of one benchmark from
breaking the others; that is the only reason for a local import in ``benchmarks/`` (numpy and
the standard library are imported at the top). Entries whose module
does not exist are left out of the parser.

Errors: a subcommand raises :class:`UsageError` for a user's mistake; ``main`` prints
``smembed: error: <one line>`` and returns 2 (``--debug`` shows the traceback instead). Any
other exception is a bug of ours and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
from collections.abc import Sequence

#: subcommand -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "train": (
        "smembed.benchmarks.train",
        "train an agent and log its sensorimotor embedding per checkpoint",
    ),
    "reproduce": ("smembed.benchmarks.reproduce", "regenerate the paper's figures and table"),
    "suite": (
        "smembed.benchmarks.suite.cli",
        "the geometry suite: experiments x algorithms x seeds on Ray, and its leaderboard",
    ),
    "demo": ("smembed.benchmarks.demo", "render a GridWorld layout and a random rollout"),
}

#: ``smembed bench <target>`` -> (module, one-line help)
BENCHES: dict[str, tuple[str, str]] = {
    "env": ("smembed.benchmarks.bench_env", "environment steps/s against FrozenLake-v1"),
    "dtw": ("smembed.benchmarks.bench_dtw", "all-pairs DTW against dtaidistance"),
    "mds": ("smembed.benchmarks.bench_mds", "classical MDS against sklearn's ClassicalMDS"),
    "lspi": ("smembed.benchmarks.bench_lspi", "LSPI per-iteration time against MushroomRL"),
    "suite": ("smembed.benchmarks.bench_suite", "suite trials on 1 and 2 Ray workers: speedup"),
    "cold": ("smembed.benchmarks.bench_cold", "first-checkpoint cost of a fresh install (numba)"),
    "scale": (
        "smembed.benchmarks.bench_scale",
        "landmark MDS at 100,000 starts beside the full method",
    ),
}


class UsageError(Exception):
    """A user's mistake (a bad flag or value, a missing file): one line, exit status 2."""


def _available(table: dict[str, tuple[str, str]]) -> dict[str, tuple[str, str]]:
    return {k: v for k, v in table.items() if importlib.util.find_spec(v[0]) is not None}


def build_parser() -> argparse.ArgumentParser:
    """Build the parser with every subcommand whose module is present."""
    parser = argparse.ArgumentParser(
        prog="smembed",
        description="Sensorimotor embedding benchmark suite: how much geometry does a policy know?",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module, help_) in _available(COMMANDS).items():
        p = sub.add_parser(name, help=help_, description=help_)
        importlib.import_module(module).add_arguments(p)
        _add_debug(p)
        p.set_defaults(_module=module)
    bench = sub.add_parser("bench", help="performance benchmarks against peer libraries")
    targets = bench.add_subparsers(dest="target", metavar="TARGET")
    targets.required = True
    for name, (module, help_) in _available(BENCHES).items():
        p = targets.add_parser(name, help=help_, description=help_)
        importlib.import_module(module).add_arguments(p)
        _add_debug(p)
        p.set_defaults(_module=module)
    return parser


def _add_debug(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--debug", action="store_true", help="show the traceback of an error, not one line"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``smembed`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except UsageError as e:
        if args.debug:
            raise
        print(f"smembed: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
