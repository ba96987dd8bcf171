"""Check the import layers with import-linter: ``python scripts/lint_imports.py [VIEW_DIR]``.

The repository keeps ``envs/ agents/ embedding/ benchmarks/ examples/`` at the top and installs
them as ``smembed.*`` through a setuptools ``package-dir`` mapping; ``smembed/`` holds a symbolic
link to each of them, so that tools that find modules by walking folders (import-linter, mypy)
see the installed layout, and a plain ``lint-imports`` at the root works. This script builds a
copy of that layout (``VIEW_DIR/smembed/...``, default ``build/imports``: hard links where the
file system allows, copies elsewhere) and runs ``lint-imports`` on it with the contracts of
``pyproject.toml``, so that a test can add a forbidden import to the copy and see its contract
break. Exit status: lint-imports' own (0 when every contract is kept).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _copy(src: str, dst: str) -> None:
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def build_view(view: Path, root: Path = ROOT) -> Path:
    """Lay out ``view/smembed`` as the installed package (Python files only); return it."""
    pkg = view / "smembed"
    if pkg.exists():
        shutil.rmtree(pkg)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    # the links to the top-level folders are followed: the copy holds their files
    shutil.copytree(root / "smembed", pkg, ignore=ignore, copy_function=_copy)
    return pkg


def lint(view: Path, root: Path = ROOT) -> subprocess.CompletedProcess[str]:
    """Run lint-imports on ``view`` with ``root``'s contracts; capture its output."""
    exe = Path(sys.executable).with_name("lint-imports")
    env = {**os.environ, "PYTHONPATH": str(view)}
    return subprocess.run(
        [str(exe), str(root / "pyproject.toml"), "--no-cache"],
        cwd=view, env=env, capture_output=True, text=True, check=False,
    )  # fmt: skip


def main() -> int:
    """Build the view and check the contracts."""
    view = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "build" / "imports"
    build_view(view)
    result = lint(view)
    print(result.stdout[result.stdout.find("Contracts") :].strip() or result.stdout)
    print(result.stderr.strip(), file=sys.stderr)
    return result.returncode


if __name__ == "__main__":
    sys.exit(main())
