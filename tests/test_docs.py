"""The README and the documentation site: short, generated where they show numbers, buildable."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from smembed.benchmarks.cli.readme import update_readme

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TEST_COMMAND = "bash scripts/setup.sh test && .venv/bin/python -m pytest -n 2"
MAIN_COMMAND = "bash scripts/setup.sh && .venv/bin/smembed train"


def test_readme_is_a_five_minute_read():
    size = len(README.read_bytes())
    assert size <= 12 * 1024, f"README.md is {size} bytes; the limit is 12 KB (move text to docs/)"


def test_readme_has_exactly_the_two_setup_commands_and_ci_runs_the_test_one():
    text = README.read_text()
    commands = re.findall(r"^bash scripts/setup\.sh.*?(?=\s+#|$)", text, re.M)
    assert commands == [MAIN_COMMAND, TEST_COMMAND]
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert TEST_COMMAND in ci  # verbatim, as a line of its own


def test_generated_text_is_up_to_date(tmp_path):
    """README blocks, docs/results.md and docs/suite.md's worked example: what
    `smembed reproduce readme` writes from results/."""
    (tmp_path / "results").symlink_to(ROOT / "results", target_is_directory=True)
    shutil.copy(README, tmp_path / "README.md")
    (tmp_path / "docs").mkdir()
    suite_page = (ROOT / "docs" / "suite.md").read_text()
    # the block starts stale: the test sees that it is rewritten from results/
    stale = suite_page.replace("<!-- suite-example:end -->", "stale\n<!-- suite-example:end -->")
    (tmp_path / "docs" / "suite.md").write_text(stale)
    update_readme(tmp_path / "results", tmp_path / "README.md")
    hint = "run `smembed reproduce readme` and commit the result"
    assert (tmp_path / "README.md").read_text() == README.read_text(), hint
    page = (tmp_path / "docs" / "results.md").read_text()
    assert page == (ROOT / "docs" / "results.md").read_text(), hint
    assert (tmp_path / "docs" / "suite.md").read_text() == suite_page, hint


def test_every_page_in_the_nav_exists_with_content():
    nav = re.findall(r":\s*([\w/.-]+\.md)\s*$|^\s*-\s*([\w/.-]+\.md)\s*$",
                     (ROOT / "mkdocs.yml").read_text(), re.M)  # fmt: skip
    pages = [a or b for a, b in nav]
    assert len(pages) >= 12
    for page in pages:
        text = (ROOT / "docs" / page).read_text()
        generated = page.startswith("api/") and "\n::: smembed." in text  # mkdocstrings fills it
        assert generated or len(text.split()) > 80, f"docs/{page} is (nearly) empty"


def test_extending_examples_run(tmp_path, monkeypatch):
    """The worked examples of docs/extending.md run as written, in order, in one namespace."""
    text = (ROOT / "docs" / "extending.md").read_text()
    code = "\n".join(re.findall(r"```python\n(.*?)```", text, re.S))
    assert code.count("def run(") == 1 and "class PointEnv" in code
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(ROOT))  # `examples.tabular_q`, as from the checkout
    namespace: dict[str, object] = {"__name__": "docs_extending"}
    exec(compile(code, "docs/extending.md", "exec"), namespace)
    assert (tmp_path / "random_walk.csv").exists()
    assert namespace["summary"].verdict.startswith(("held", "did not hold"))  # type: ignore[attr-defined]


@pytest.mark.slow
def test_mkdocs_build_strict(tmp_path):
    """`mkdocs build --strict`: a broken link, snippet, figure or API reference fails the build."""
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT, capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    api = (site / "api" / "embedding" / "index.html").read_text()
    assert "Sensorimotor embedding of" in api  # evaluate's docstring, read through the source view
    assert "smembed.agents.lspi" in (site / "api" / "agents" / "index.html").read_text()
    assert (site / "results" / "figure1" / "figure1.png").exists()
    assert "checkpoint  timesteps" in (site / "getting-started" / "index.html").read_text()


def test_pages_of_other_parts_join_the_nav_when_they_exist(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    hooks = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(hooks)  # type: ignore[union-attr]
    (tmp_path / "reliability.md").write_text("# R\n")
    (tmp_path / "measures.md").write_text("# M\n")
    nav = [{"Home": "index.md"}, {"Measuring a policy": "measuring.md"}, {"Extending": "x.md"}]
    hooks._add_later_pages(nav, tmp_path)
    assert [next(iter(e)) for e in nav] == [
        "Home", "Measuring a policy", "Measures", "Extending", "Reliability and security",
    ]  # fmt: skip
    hooks._add_later_pages(nav, tmp_path)
    assert len(nav) == 5  # listed once
