"""No module of ``benchmarks/`` or ``embedding/`` over 600 lines (issue 32).

A module's length is its number of lines, as ``wc -l`` counts them (docstrings, comments and
blank lines included): what a reader scrolls through. A module that must be longer is in
:data:`LONGER` with its limit and the reason; :data:`PENDING` holds the modules that another
branch is splitting now. The test fails when a module not listed is over the limit, when a
listed one grows past its number, and when a listed one is back under the limit (take it off
the list). ``.venv/bin/python tests/test_module_length.py`` lists the modules over 400 lines.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("benchmarks", "embedding")
LIMIT = 600

#: Modules that must be longer than :data:`LIMIT`: path -> (most lines, why). None must so far:
#: every module over the limit had parts that do different things (issue 32 split them).
LONGER: dict[str, tuple[int, str]] = {}

#: Modules over the limit that other branches of issue 32 are splitting in parallel (train,
#: leaderboard and runner of the suite, the scale benchmark): path -> its length in this branch,
#: which it may not exceed. The lead empties this at merge, once those splits are in.
PENDING: dict[str, int] = {}


def lengths(root: Path = ROOT, folders: tuple[str, ...] = FOLDERS) -> dict[str, int]:
    """Lines of every module under ``folders`` of ``root``: path (posix, from root) -> lines."""
    return {
        path.relative_to(root).as_posix(): len(path.read_text(encoding="utf-8").splitlines())
        for folder in folders
        for path in sorted((root / folder).rglob("*.py"))
    }


def problems(
    found: dict[str, int],
    longer: dict[str, tuple[int, str]] | None = None,
    pending: dict[str, int] | None = None,
    limit: int = LIMIT,
) -> list[str]:
    """What breaks the rule, one line each (empty: it holds)."""
    longer = LONGER if longer is None else longer
    pending = PENDING if pending is None else pending
    out = []
    for path, n in sorted(found.items()):
        if n > limit and path not in longer and path not in pending:
            out.append(f"{path} has {n} lines; the limit is {limit} (split it by what each part "
                       "does, or add it to LONGER with the reason)")  # fmt: skip
    for path, (most, why) in sorted(longer.items()):
        if not why.strip():
            out.append(f"LONGER[{path!r}] must say why the module must be longer")
        if found.get(path, 0) > most:
            out.append(f"{path} has {found[path]} lines; LONGER allows {most}")
    for path, most in sorted(pending.items()):
        if found.get(path, 0) > most:
            out.append(f"{path} has {found[path]} lines; PENDING allows {most} until its split")
    for path in sorted({*longer, *pending}):
        if found.get(path, 0) <= limit:
            out.append(f"{path} is not over {limit} lines (or gone): take it off the list")
    return out


def test_no_module_over_600_lines():
    found = lengths()
    assert "embedding/pipeline.py" in found and "benchmarks/__init__.py" in found
    broken = problems(found)
    assert not broken, "\n".join(broken)


def test_the_rule_fails_on_a_long_module_a_grown_one_and_a_stale_entry(tmp_path):
    (tmp_path / "embedding").mkdir()
    (tmp_path / "embedding" / "short.py").write_text("x = 1\n" * 600)
    (tmp_path / "embedding" / "long.py").write_text("x = 1\n" * 601)
    found = lengths(tmp_path, ("embedding",))
    assert found == {"embedding/long.py": 601, "embedding/short.py": 600}
    assert problems(found, {}, {}) == [
        "embedding/long.py has 601 lines; the limit is 600 (split it by what each part does, "
        "or add it to LONGER with the reason)"
    ]
    assert problems(found, {"embedding/long.py": (601, "a table of constants")}, {}) == []
    assert problems(found, {"embedding/long.py": (650, " ")}, {}) == [
        "LONGER['embedding/long.py'] must say why the module must be longer"
    ]
    assert problems(found, {}, {"embedding/long.py": 601}) == []
    assert problems(found, {}, {"embedding/long.py": 600}) == [
        "embedding/long.py has 601 lines; PENDING allows 600 until its split"
    ]
    assert problems(found, {}, {"embedding/long.py": 601, "embedding/short.py": 700}) == [
        "embedding/short.py is not over 600 lines (or gone): take it off the list"
    ]


if __name__ == "__main__":
    for where, n in sorted(lengths().items(), key=lambda item: -item[1]):
        if n > 400:
            print(f"{n:5d}  {where}{'  (pending)' if where in PENDING else ''}")
    sys.exit(1 if problems(lengths()) else 0)
