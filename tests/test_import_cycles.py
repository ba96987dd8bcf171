"""No import cycle in ``smembed``, counting the imports inside functions (issue 32).

import-linter checks the layers on module-level imports; an import written inside a function
(330 of 693 in ``benchmarks/`` are) is invisible to it, and two modules that import each other
that way work only as long as nobody moves an import to the top. This test builds the import
graph from the source: every ``import`` and ``from ... import`` anywhere in every module of the
package (in functions, methods, ``try`` blocks, ``if TYPE_CHECKING:`` alike), and fails naming
each cycle it finds. Imports by string (``importlib.import_module``, gymnasium entry points) are
not read.

The package's files are the folders of ``[tool.setuptools.package-dir]`` in ``pyproject.toml``
(``envs/`` is ``smembed.envs``, ...; ``smembed/`` itself contributes only its own ``*.py``, its
links to the other folders are not followed). Relative imports are resolved, and
``from pkg import name`` is an edge to the module ``pkg.name`` when there is one, else to
``pkg`` (its ``__init__``: a re-exported name).

The rule for packages. Importing ``a.b.c`` runs ``a/__init__`` and ``a/b/__init__`` first, if
they have not run yet. For a module inside ``a.b`` they always have (started, at least): Python
imports a package before anything in it, and importing a submodule of a package that is still
being initialised works. So

- an import of ``a.b.c`` from module ``m`` is an edge ``m -> a.b.c``, and an edge ``m -> p`` for
  each package ``p`` above ``a.b.c`` that does not contain ``m`` (its ``__init__`` may run now);
- the packages that contain ``m`` get no edge from that: ``pkg/__init__.py`` re-exporting
  ``pkg.sub``, while ``pkg.sub`` imports ``pkg.other``, is not a cycle;
- but ``pkg.sub`` importing a name of ``pkg`` itself (``from pkg import Name``, ``import pkg``,
  ``from . import Name``) is the edge ``pkg.sub -> pkg``, and with the re-export that is a cycle:
  the name exists only if ``pkg/__init__`` got past it before ``pkg.sub`` was imported.
"""

from __future__ import annotations

import ast
import os
from collections.abc import Iterator
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: pytest depends on tomli there
    import tomli as tomllib  # type: ignore[no-redef]

ROOT = Path(__file__).resolve().parents[1]

Graph = dict[str, set[str]]


def package_dirs(pyproject: Path = ROOT / "pyproject.toml") -> dict[str, Path]:
    """Package name -> folder, from ``[tool.setuptools.package-dir]``."""
    config = tomllib.loads(pyproject.read_text(encoding="utf-8"))
    mapping = config["tool"]["setuptools"]["package-dir"]
    return {name: (pyproject.parent / folder).resolve() for name, folder in mapping.items()}


def modules(dirs: dict[str, Path]) -> dict[str, Path]:
    """Every module of the packages: dotted name -> file (``pkg/__init__.py`` is ``pkg``).

    Links to folders are not followed, so ``smembed/``'s links to ``envs/`` ... are not walked
    twice; those folders come in through their own entries of ``dirs``.
    """
    found: dict[str, Path] = {}
    for package, folder in dirs.items():
        for here, subdirs, files in os.walk(folder):  # followlinks=False
            subdirs[:] = sorted(d for d in subdirs if d != "__pycache__")
            rel = Path(here).relative_to(folder).parts
            for file in sorted(f for f in files if f.endswith(".py")):
                stem = file[: -len(".py")]
                parts = (package, *rel) if stem == "__init__" else (package, *rel, stem)
                found[".".join(parts)] = Path(here) / file
    return found


def _imported(tree: ast.AST, module: str, is_package: bool) -> Iterator[tuple[str, str | None]]:
    """``(module, name)`` of every import in ``tree``: ``import a.b`` gives ``("a.b", None)``."""
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, None
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                yield base, None if alias.name == "*" else alias.name


def _known(name: str, known: dict[str, Path]) -> str | None:
    """The longest prefix of the dotted ``name`` that is one of ours, or None."""
    parts = name.split(".")
    for end in range(len(parts), 0, -1):
        prefix = ".".join(parts[:end])
        if prefix in known:
            return prefix
    return None


def _contains(package: str, module: str) -> bool:
    return module == package or module.startswith(package + ".")


def import_graph(dirs: dict[str, Path]) -> Graph:
    """Module -> the modules of ours it imports (the rule of the module docstring)."""
    known = modules(dirs)
    graph: Graph = {m: set() for m in known}
    for module, path in known.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        is_package = path.name == "__init__.py"
        for base, name in _imported(tree, module, is_package):
            full = f"{base}.{name}" if name else base
            target = full if full in known else _known(base, known)
            if target is None:
                continue  # not ours
            parts = target.split(".")
            above = [".".join(parts[:end]) for end in range(1, len(parts))]
            for t in (*above, target):
                if t in known and not _contains(t, module):
                    graph[module].add(t)
            if target != module and _contains(target, module):
                # `import pkg` or `from pkg import Name` from inside pkg: a name of pkg's
                # __init__ (its re-exports), which it must have set already
                graph[module].add(target)
    return graph


def cycles(graph: Graph) -> list[list[str]]:
    """Every simple cycle, each starting at its smallest module, sorted.

    networkx's ``simple_cycles`` (networkx comes with torch); without networkx, each strongly
    connected component of more than one module (scipy), which holds one cycle at least.
    """
    try:
        import networkx as nx
    except ImportError:  # pragma: no cover - torch depends on networkx
        return _components(graph)
    g = nx.DiGraph([(a, b) for a, targets in graph.items() for b in targets])
    g.add_nodes_from(graph)
    found = []
    for cycle in nx.simple_cycles(g):
        start = cycle.index(min(cycle))
        found.append(cycle[start:] + cycle[:start])
    return sorted(found)


def _components(graph: Graph) -> list[list[str]]:
    import numpy as np
    import scipy.sparse
    from scipy.sparse.csgraph import connected_components

    names = sorted(graph)
    index = {m: i for i, m in enumerate(names)}
    edges = [(index[a], index[b]) for a in names for b in graph[a]]
    rows, cols = zip(*edges, strict=True) if edges else ((), ())
    adjacency = scipy.sparse.csr_matrix(
        (np.ones(len(rows)), (rows, cols)), shape=(len(names), len(names))
    )
    _, labels = connected_components(adjacency, directed=True, connection="strong")
    groups: dict[int, list[str]] = {}
    for m, label in zip(names, labels, strict=True):
        groups.setdefault(int(label), []).append(m)
    return sorted(g for g in groups.values() if len(g) > 1)


def _say(found: list[list[str]]) -> str:
    return "import cycles (imports inside functions count):\n" + "\n".join(
        "  " + " -> ".join([*c, c[0]]) for c in found
    )


def test_the_package_has_no_import_cycle():
    dirs = package_dirs()
    graph = import_graph(dirs)
    assert "smembed.embedding.pipeline" in graph and "smembed._checks" in graph
    assert "smembed.embedding.distances" in graph["smembed.embedding.pipeline"]
    found = cycles(graph)
    assert not found, _say(found)


def _package(tmp_path: Path, files: dict[str, str]) -> dict[str, Path]:
    """Write ``files`` (path -> source) under ``tmp_path/src`` as the package ``pkg``."""
    src = tmp_path / "src"
    for rel, text in files.items():
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        (src / rel).write_text(text)
    return {"pkg": src}


def test_a_cycle_through_an_import_inside_a_function_is_found(tmp_path):
    dirs = _package(tmp_path, {
        "__init__.py": "",
        "a.py": "from pkg.b import g\n\ndef f():\n    return g()\n",
        "b.py": "def g():\n    from . import a\n    return a\n",
        "c.py": "import pkg.a\n",
    })  # fmt: skip
    graph = import_graph(dirs)
    assert graph["pkg.c"] == {"pkg.a"}
    found = cycles(graph)
    assert found == [["pkg.a", "pkg.b"]]
    assert "pkg.a -> pkg.b -> pkg.a" in _say(found)
    assert _components(graph) == [["pkg.a", "pkg.b"]]


def test_a_re_export_is_a_cycle_only_where_the_module_imports_its_package(tmp_path):
    files = {
        "__init__.py": "from pkg.sub.one import f\n",
        "sub/__init__.py": "from .one import f\n",
        "sub/one.py": "from pkg.sub import two\nfrom pkg.other import h\n\ndef f(): ...\n",
        "sub/two.py": "import pkg.sub.three\n",
        "sub/three.py": "",
        "other.py": "def h(): ...\n",
    }
    graph = import_graph(_package(tmp_path, files))
    assert graph["pkg.sub.one"] == {"pkg.sub.two", "pkg.other"}
    assert graph["pkg"] == {"pkg.sub", "pkg.sub.one"}  # pkg/__init__ runs sub/__init__ first
    assert cycles(graph) == []
    # the module takes a name from its own package's re-exports: now it is a cycle
    files["sub/two.py"] = "def g():\n    from pkg.sub import f\n"
    graph = import_graph(_package(tmp_path, files))
    assert cycles(graph) == [["pkg.sub", "pkg.sub.one", "pkg.sub.two"]]
    # and a module of another package that imports pkg.sub's modules runs pkg.sub's __init__
    files["sub/two.py"] = ""
    files["other.py"] = "def h():\n    from pkg.sub.three import x\n"
    graph = import_graph(_package(tmp_path, files))
    assert graph["pkg.other"] == {"pkg.sub", "pkg.sub.three"}
    assert cycles(graph) == [["pkg.other", "pkg.sub", "pkg.sub.one"]]


if __name__ == "__main__":
    print(_say(cycles(import_graph(package_dirs()))))
