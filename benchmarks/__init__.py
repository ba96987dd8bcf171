"""Wiring of ``envs``, ``agents`` and ``embedding``: the ``smembed`` CLI, training, reproductions.

Nothing in the library imports this package. Its parts (``docs/development.md``):
``common`` at the bottom; ``train`` on it; ``suite`` and ``reproduce`` (independent of each
other) on ``train``; ``bench`` on those; ``cli`` on top, the one part that imports all the others.
import-linter holds these layers (``[tool.importlinter]`` in ``pyproject.toml``).

Modules of the earlier flat layout are not kept as copies: importing one raises a
``ModuleNotFoundError`` that names its new place (``smembed.benchmarks.bench_dtw`` ->
``smembed.benchmarks.bench.dtw``).
"""

from __future__ import annotations

import sys
from importlib.abc import MetaPathFinder
from typing import Any

#: Old module -> new module (the split of ``benchmarks/`` into parts).
MOVED: dict[str, str] = {
    **{f"{__name__}.bench_{b}": f"{__name__}.bench.{b}"
       for b in ("env", "dtw", "mds", "lspi", "suite", "cold", "scale")},
    f"{__name__}.timing": f"{__name__}.common.timing",
    f"{__name__}.demo": f"{__name__}.cli.demo",
    f"{__name__}.zoo": f"{__name__}.cli.zoo",
    f"{__name__}.experiments": f"{__name__}.reproduce",
    **{f"{__name__}.experiments.{e}": f"{__name__}.reproduce.{e}"
       for e in ("_grid", "_eye", "beyond_eye", "beyond_grid", "figure1", "figure2", "figure6",
                 "measures", "scree", "table1", "ties")},
}  # fmt: skip


class _MovedFinder(MetaPathFinder):
    """Answer an import of a moved module with one line that names its new place."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> None:
        if fullname in MOVED:
            raise ModuleNotFoundError(
                f"{fullname} moved to {MOVED[fullname]} (benchmarks/ is split into parts: "
                "docs/development.md)",
                name=fullname,
            )
        return None


if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
    sys.meta_path.insert(0, _MovedFinder())
