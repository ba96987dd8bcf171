"""``python -m smembed.benchmarks``: the same as the ``smembed`` command.

A SIGINT or SIGTERM while the command line is imported ends it with one line and 130 or 143,
as it does once :func:`~smembed.benchmarks.cli.main` runs (which installs its own handlers).
"""

import signal
import sys


def _starting(signum: int, frame: object) -> None:
    print(f"smembed: stopped by {signal.Signals(signum).name} while starting", file=sys.stderr)
    sys.exit(128 + signum)


for _signum in (signal.SIGINT, signal.SIGTERM):
    signal.signal(_signum, _starting)

from smembed.benchmarks.cli import main  # noqa: E402  (after the handlers: they cover it)

sys.exit(main())
