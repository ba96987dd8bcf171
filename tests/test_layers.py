"""The import layers (DESIGN.md) hold, and a forbidden import breaks them (import-linter)."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("lint_imports", ROOT / "scripts" / "lint_imports.py")
lint_imports = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(lint_imports)

pytestmark = pytest.mark.skipif(
    not Path(sys.executable).with_name("lint-imports").exists(),
    reason="import-linter is installed by the test extra",
)


def test_the_tree_keeps_every_contract(tmp_path):
    result = lint_imports.lint(lint_imports.build_view(tmp_path).parent)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "5 kept, 0 broken" in result.stdout


@pytest.mark.parametrize(
    ("where", "line", "contract"),
    [
        ("embedding/_bad.py", "import smembed.envs", "embedding imports neither"),
        ("envs/_bad.py", "from smembed.agents import LSPI", "envs imports nothing of ours"),
        ("agents/_bad.py", "import smembed.benchmarks.train", "library layers"),
        ("benchmarks/common/_bad.py", "import smembed.benchmarks.suite", "benchmarks parts"),
        ("benchmarks/suite/_bad.py", "import smembed.benchmarks.reproduce", "benchmarks parts"),
        ("benchmarks/train/_bad.py", "from smembed.benchmarks import cli", "benchmarks parts"),
    ],
)
def test_a_forbidden_import_breaks_its_contract(tmp_path, where, line, contract):
    pkg = lint_imports.build_view(tmp_path)
    (pkg / where).write_text(f'"""A forbidden import, added by the test."""\n\n{line}\n')
    result = lint_imports.lint(tmp_path)
    assert result.returncode != 0
    broken = [ln for ln in result.stdout.splitlines() if ln.rstrip().endswith("BROKEN")]
    assert any(contract in ln for ln in broken), result.stdout


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("smembed.benchmarks.bench_dtw", "smembed.benchmarks.bench.dtw"),
        ("smembed.benchmarks.experiments", "smembed.benchmarks.reproduce"),
        ("smembed.benchmarks.zoo", "smembed.benchmarks.cli.zoo"),
    ],
)
def test_a_module_of_the_flat_layout_names_its_new_place(old, new):
    import importlib

    with pytest.raises(ModuleNotFoundError, match=f"{old} moved to {new} "):
        importlib.import_module(old)
    with pytest.raises(ModuleNotFoundError, match=f"{old} moved to {new} "):
        importlib.import_module(f"{old}.anything")  # a module below a moved package: the same
    importlib.import_module(new)
