"""A griffe extension (mkdocs.yml's ``extensions:``): the docstrings' Sphinx roles become links.

The docstrings name other objects the way Sphinx reads them (``:func:`evaluate```,
``:class:`~embedding.recipes.MazeTask```, ``:meth:`fit```); mkdocstrings does not, and would show
the roles as text. Once griffe has loaded the package, and before mkdocstrings renders anything,
:class:`SphinxRoles` rewrites each role of each docstring into a cross-reference of
mkdocs-autorefs, ``<autoref identifier="smembed.embedding.evaluate" optional>``, around the text
Sphinx would show (``~a.b.c`` shows ``c``). The docstrings in the repository are not edited.

**Resolution** (Sphinx's Python domain, with our package as the outermost scope), first match wins:

1. *scoped*: the name after each scope that encloses the docstring's object, innermost first
   (the object, its class, its module, ... the package ``smembed``): ``:meth:`fit``` in a method
   of ``ClassicalMDS`` is ``ClassicalMDS.fit``; ``:func:`embedding.evaluate``` anywhere is
   ``smembed.embedding.evaluate``;
2. *absolute*: the name as written (``smembed.agents.lspi``);
3. *by suffix* (Sphinx's leading ``.``, here for every name): the one object of the package whose
   path has the name's parts, in order, ending with its last (``:class:`UsageError``` is
   ``smembed.benchmarks.common.errors.UsageError``); among several, the one nearest to the
   docstring, if one is nearest.

A name that resolves to nothing (another library's object, an attribute griffe cannot see, two
objects equally near) is rendered as code, and listed in the build's log (level INFO). The link is
``optional``: an object that resolves but is not rendered (a private one, one without a docstring)
is shown as code too, instead of failing ``mkdocs build --strict``. Roles in fenced code and doctest
lines (``>>>``, ``...``) are shown as written.

**Comments as docstrings.** Constants are documented the Sphinx way, by ``#:`` comments on the
lines above the assignment (``#: Trajectory distances by name; ...`` above ``DISTANCES = {...}``),
which griffe does not read: without them mkdocstrings would not render the constants, and the many
``:data:`DISTANCES``` would have nothing to link to. :func:`comment_docstrings` makes such a comment
the attribute's docstring (as the griffe-sphinx extension does), and elides a value longer than
:data:`LONG_VALUE` characters (``MEASURES: list[Measure] = ...``: the docstring says what it holds).
"""

from __future__ import annotations

import functools
import html
import logging
import re
from collections import defaultdict
from collections.abc import Callable, Iterator
from typing import Any

from griffe import (
    Alias,
    AliasResolutionError,
    Attribute,
    CyclicAliasError,
    Docstring,
    Extension,
    GriffeLoader,
    Module,
    Object,
)

#: ``:role:`target``` and ``:py:role:`target```; an explicit title (``:func:`title <target>```) too
ROLE = re.compile(r":(?:py:)?(?P<role>[a-z]+):`(?P<body>[^`]+)`")
_TITLED = re.compile(r"(?P<title>.*?)\s*<(?P<target>[^<>]+)>")
_FENCE = re.compile(r"(`{3,}|~{3,})")
_DOCTEST = (">>>", "... ")
_LOG = logging.getLogger("mkdocs.plugins.smembed.sphinx_roles")
#: an attribute's value longer than this (as code) is shown as ``...``
LONG_VALUE = 100


class SphinxRoles(Extension):
    """Rewrite the Sphinx roles of a package's docstrings into autorefs cross-references.

    Parameters
    ----------
    packages : list of str, optional
        The top-level packages whose docstrings are rewritten; all that griffe loads by default.
    """

    def __init__(self, packages: list[str] | None = None) -> None:
        super().__init__()
        self.packages = packages
        self.linked = 0
        self.unresolved: dict[str, list[str]] = {}

    def on_package(self, *, pkg: Module, loader: GriffeLoader, **kwargs: Any) -> None:
        """Rewrite every docstring of ``pkg`` (the object tree is complete here)."""
        if self.packages is not None and pkg.name not in self.packages:
            return
        commented = comment_docstrings(pkg, loader)
        resolver = Resolver(pkg)
        for obj in _objects(pkg):
            if obj.docstring is not None:
                link = functools.partial(self._link, obj=obj, resolver=resolver)
                obj.docstring.value = rewrite(obj.docstring.value, link)
        left = sum(map(len, self.unresolved.values()))
        names = ", ".join(f"{name} ({len(at)})" for name, at in sorted(self.unresolved.items()))
        _LOG.info(
            "%s: %d attributes documented by #: comments; %d Sphinx roles linked, %d left as code "
            "(not in the package): %s",
            pkg.name, commented, self.linked, left, names or "none",
        )  # fmt: skip

    def _link(self, match: re.Match[str], obj: Object, resolver: Resolver) -> str:
        title, target = _title_and_target(match["body"])
        identifier = resolver.resolve(target.lstrip("."), obj)
        if identifier is None:
            self.unresolved.setdefault(target, []).append(obj.path)
            return f"`{title}`"
        self.linked += 1
        code = f"<code>{html.escape(title)}</code>"
        return f'<autoref identifier="{identifier}" optional>{code}</autoref>'


class Resolver:
    """Find the object a name in a docstring of ``package`` means (see the module's docstring)."""

    def __init__(self, package: Module) -> None:
        self.package = package
        self._by_name: dict[str, list[str]] = defaultdict(list)
        for obj in _objects(package):
            self._by_name[obj.name].append(obj.path)

    def resolve(self, name: str, context: Object) -> str | None:
        """Return the path of what ``name`` means in a docstring of ``context`` (None: nothing)."""
        scope: Object | None = context
        while scope is not None:
            if self._exists(f"{scope.path}.{name}"):
                return f"{scope.path}.{name}"
            scope = scope.parent
        if self._exists(name):
            return name
        return self._by_suffix(name, context.path)

    def _exists(self, path: str) -> bool:
        root, _, rest = path.partition(".")
        if root != self.package.name:
            return False
        try:
            found = self.package.get_member(rest) if rest else self.package
            if isinstance(found, Alias):
                found.final_target  # noqa: B018 (resolves, or raises for another library's object)
        except (KeyError, AliasResolutionError, CyclicAliasError):
            return False
        return True

    def _by_suffix(self, name: str, near: str) -> str | None:
        parts = name.split(".")
        found = [path for path in self._by_name.get(parts[-1], []) if _in_order(parts, path)]
        if len(found) <= 1:
            return found[0] if found else None
        shared = [len(_common_prefix(path, near)) for path in found]
        best = [path for path, n in zip(found, shared, strict=True) if n == max(shared)]
        return best[0] if len(best) == 1 else None


def comment_docstrings(package: Module, loader: GriffeLoader) -> int:
    """Give each attribute of ``package`` without a docstring the ``#:`` comment above it, if any.

    Returns the number of attributes that got one.
    """
    count = 0
    for attr in _objects(package):
        if not isinstance(attr, Attribute) or attr.docstring is not None or attr.lineno is None:
            continue
        try:
            lines = loader.lines_collection[attr.filepath]  # type: ignore[index]
        except KeyError:
            continue
        above = attr.lineno - 1  # 0-based: the assignment's line, then the first comment line
        while above > 0 and lines[above - 1].lstrip().startswith("#:"):
            above -= 1
        comment = [line.lstrip().removeprefix("#:") for line in lines[above : attr.lineno - 1]]
        if not comment:
            continue
        attr.docstring = Docstring(
            "\n".join(line.removeprefix(" ") for line in comment),
            lineno=above + 1,
            endlineno=attr.lineno - 1,
            parent=attr,
            parser=loader.docstring_parser,
            parser_options=loader.docstring_options,
        )
        if attr.value is not None and len(str(attr.value)) > LONG_VALUE:
            attr.value = "..."
        count += 1
    return count


def rewrite(text: str, link: Callable[[re.Match[str]], str]) -> str:
    """Replace each role of ``text`` by ``link(match)``, except in fenced code and doctest lines."""
    lines = text.splitlines(keepends=True)
    fence: str | None = None
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        opening = _FENCE.match(stripped)
        if fence is not None:
            fence = None if opening and opening[1].startswith(fence) else fence
        elif opening:
            fence = opening[1]
        elif not stripped.startswith(_DOCTEST):
            lines[i] = ROLE.sub(link, line)
    return "".join(lines)


def _title_and_target(body: str) -> tuple[str, str]:
    """Sphinx's title and target of a role's text: ``~a.b`` shows ``b``; ``t <a.b>`` shows ``t``."""
    if titled := _TITLED.fullmatch(body):
        return titled["title"], titled["target"].lstrip("~")
    target = body.lstrip("~")
    return (target.rsplit(".", 1)[-1] if body.startswith("~") else target.lstrip(".")), target


def _objects(obj: Object) -> Iterator[Object]:
    """Yield ``obj`` and its members, recursively; not aliases (their docstrings are others')."""
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _objects(member)  # type: ignore[arg-type]


def _in_order(parts: list[str], path: str) -> bool:
    """Whether ``parts`` occur in ``path``'s parts in order, the last one last."""
    remaining = iter(path.split("."))
    return path.endswith(f".{parts[-1]}") and all(part in remaining for part in parts)


def _common_prefix(a: str, b: str) -> list[str]:
    shared = []
    for x, y in zip(a.split("."), b.split("."), strict=False):
        if x != y:
            break
        shared.append(x)
    return shared
