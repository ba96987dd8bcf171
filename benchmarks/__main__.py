"""``python -m benchmarks``: the same as the ``smembed`` command."""

import sys

from smembed.benchmarks.cli import main

sys.exit(main())
