"""No library function over 80 lines and at most 10 over 60 (issue 24), numba kernels excepted.

A function's length is the span of its source lines, from ``def`` to its last line: signature,
docstring and body, as issue 24 counted them (``evaluate`` 152, 35 functions over 60). Nested
functions and methods count on their own. A numba kernel (decorated with ``numba.njit``,
``numba.jit``, ``njit``, ``jit`` or ``numba.vectorize``) is excepted: it is a loop written out
for the compiler, which cannot call back into helpers cheaply.

``.venv/bin/python tests/test_function_length.py`` lists every function over 60 lines, longest
first. :data:`PENDING` holds the functions over 80 lines not yet shortened, each with the length
it may not exceed; the test fails when one grows, when one is back under 80 (take it off the
list), and when the functions over 60 (pending ones included) are more than :data:`MAX_OVER_60`.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("envs", "agents", "embedding", "benchmarks")
HARD, SOFT = 80, 60
#: The limit on functions over :data:`SOFT` lines (issue 24 asks for 10).
MAX_OVER_60 = 10
NUMBA_DECORATORS = {"njit", "jit", "vectorize", "guvectorize"}
#: Functions over 80 lines that another change is shortening: ``path::qualname`` -> the most
#: lines each may have until then.
PENDING: dict[str, int] = {}


class Function(NamedTuple):
    """A function of the library and its length in lines."""

    lines: int
    where: str  # path::qualname
    line: int


def _is_numba(node: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    for deco in node.decorator_list:
        target = deco.func if isinstance(deco, ast.Call) else deco
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in NUMBA_DECORATORS:
            return True
    return False


def _walk(tree: ast.AST, prefix: str) -> list[tuple[str, ast.FunctionDef | ast.AsyncFunctionDef]]:
    found = []
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            found.append((prefix + node.name, node))
            found += _walk(node, f"{prefix}{node.name}.")
        elif isinstance(node, ast.ClassDef):
            found += _walk(node, f"{prefix}{node.name}.")
        else:
            found += _walk(node, prefix)
    return found


def functions(root: Path = ROOT) -> list[Function]:
    """Every function of the library folders but numba kernels, longest first."""
    out = []
    for folder in FOLDERS:
        for path in sorted((root / folder).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for name, node in _walk(tree, ""):
                if not _is_numba(node):
                    lines = (node.end_lineno or node.lineno) - node.lineno + 1
                    where = f"{path.relative_to(root).as_posix()}::{name}"
                    out.append(Function(lines, where, node.lineno))
    return sorted(out, reverse=True)


def test_no_function_over_80_lines_and_at_most_10_over_60():
    found = functions()
    over_80 = {f.where: f.lines for f in found if f.lines > HARD}
    grown = {w: (n, PENDING[w]) for w, n in over_80.items() if w in PENDING and n > PENDING[w]}
    assert not grown, f"pending functions grew (lines, allowed): {grown}"
    new = sorted(set(over_80) - set(PENDING))
    assert not new, f"functions over {HARD} lines: {[(w, over_80[w]) for w in new]}"
    done = sorted(set(PENDING) - set(over_80))
    assert not done, f"now at most {HARD} lines, take them off PENDING: {done}"
    over_60 = [(f.where, f.lines) for f in found if f.lines > SOFT]
    assert len(over_60) <= MAX_OVER_60, f"{len(over_60)} functions over {SOFT} lines: {over_60}"


def test_the_count_sees_methods_nested_functions_and_excepts_numba_kernels(tmp_path):
    def body(indent):
        return "".join(f"{' ' * indent}x{i} = {i}\n" for i in range(70))

    for folder in FOLDERS:
        (tmp_path / folder).mkdir()
    (tmp_path / "envs" / "m.py").write_text(
        f"import numba\n\n@numba.njit(cache=True)\ndef kernel():\n{body(4)}\n"
        f"class A:\n    def method(self):\n        def inner():\n{body(12)}"
        "        return inner\n\n\ndef short():\n    return 1\n"
    )
    found = {f.where: f.lines for f in functions(tmp_path)}
    assert found == {
        "envs/m.py::A.method": 73,
        "envs/m.py::A.method.inner": 71,
        "envs/m.py::short": 2,
    }


if __name__ == "__main__":
    listing = [f for f in functions() if f.lines > SOFT]
    for f in listing:
        print(f"{f.lines:4d}  {f.where.split('::')[0]}:{f.line}  {f.where.split('::')[1]}")
    print(f"{len(listing)} over {SOFT} lines, {sum(f.lines > HARD for f in listing)} over {HARD}")
    sys.exit(0)
