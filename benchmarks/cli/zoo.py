"""``smembed zoo train|enjoy ...``: rl-baselines3-zoo with LSPI registered, and our envs known.

rl-baselines3-zoo takes its algorithms from the dictionary ``rl_zoo3.ALGOS``; :func:`register`
adds ``lspi`` (:class:`smembed.agents.LSPI`) to it and imports our env packages, so that the
zoo's own ``train`` and ``enjoy`` run it like any of theirs::

    smembed zoo train --algo lspi --env GridWorld-v0 -f logs
    smembed zoo enjoy --algo lspi --env GridWorld-v0 -f logs --no-render -n 200
    python -m smembed.benchmarks.cli.zoo train ...        # the same, without the console script

Everything after ``train`` / ``enjoy`` is the zoo's own flags. For ``--algo lspi`` without
``-conf``, the hyperparameters are ours (``benchmarks/hyperparams/lspi.yml``, the zoo's format);
the zoo has none for it. From a script of your own: ``register()`` and then
``rl_zoo3.train.train()``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

#: Env packages imported (and so registered) for the zoo.
GYM_PACKAGES = ("smembed.envs", "smembed.embedding.recipes")


def register() -> None:
    """Add ``lspi`` to ``rl_zoo3.ALGOS`` and register our env ids (idempotent).

    Raises
    ------
    ImportError
        rl-baselines3-zoo is not installed (says what to install).
    """
    import importlib

    try:
        import rl_zoo3
    except ImportError as e:
        raise ImportError("smembed zoo needs rl-baselines3-zoo: pip install rl_zoo3") from e
    from smembed.agents.lspi import LSPI

    rl_zoo3.ALGOS.setdefault("lspi", LSPI)
    for package in GYM_PACKAGES:
        importlib.import_module(package)


def zoo_argv(action: str, args: Sequence[str]) -> list[str]:
    """Return the zoo's ``sys.argv`` for ``action``, with our ``lspi.yml`` where needed."""
    from smembed.benchmarks.train import HYPERPARAMS_DIR

    argv = [f"rl_zoo3.{action}", *args]
    algo = None
    for i, a in enumerate(args):
        if a == "--algo" and i + 1 < len(args):
            algo = args[i + 1]
        elif a.startswith("--algo="):
            algo = a.split("=", 1)[1]
    has_conf = any(a in ("-conf", "--conf-file") or a.startswith("--conf-file=") for a in args)
    if action == "train" and algo == "lspi" and not has_conf:
        argv += ["-conf", str(HYPERPARAMS_DIR / "lspi.yml")]
    return argv


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``train`` or ``enjoy``, then the zoo's own flags."""
    parser.add_argument("action", choices=("train", "enjoy"), help="the zoo script to run")
    parser.add_argument(
        "zoo_args", nargs=argparse.REMAINDER, metavar="...", help="the zoo's flags, as they are"
    )


def run(args: argparse.Namespace) -> int:
    """Register, then hand over to ``rl_zoo3.train.train`` or ``rl_zoo3.enjoy.enjoy``."""
    register()
    saved = sys.argv
    sys.argv = zoo_argv(args.action, args.zoo_args)
    try:
        if args.action == "train":
            from rl_zoo3.train import train

            train()
        else:
            from rl_zoo3.enjoy import enjoy

            enjoy()
    finally:
        sys.argv = saved
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m smembed.benchmarks.cli.zoo train|enjoy ...``."""
    parser = argparse.ArgumentParser(prog="python -m smembed.benchmarks.cli.zoo")
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
