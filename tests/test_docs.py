"""The README and the documentation site: short, generated where they show numbers, buildable."""

from __future__ import annotations

import inspect
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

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
    """README blocks, docs/results.md, docs/leaderboard.md and docs/suite.md's worked example:
    what `smembed reproduce readme` writes from results/."""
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
    board = (tmp_path / "docs" / "leaderboard.md").read_text()
    assert board == (ROOT / "docs" / "leaderboard.md").read_text(), hint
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


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site, built once by `mkdocs build --strict` (a broken link, snippet, figure or API
    reference fails the build).

    Run from another folder (``-f .../mkdocs.yml``): every path the build reads must resolve
    against the repository, not the current folder.
    """
    elsewhere = tmp_path_factory.mktemp("cwd")
    site = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    build = ["build", "--strict", "-f", str(ROOT / "mkdocs.yml"), "--site-dir", str(site)]
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", *build],
        cwd=elsewhere, capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    return site


@pytest.mark.slow
def test_mkdocs_build_strict(site):
    api = (site / "api" / "embedding" / "index.html").read_text()
    assert "Sensorimotor embedding of" in api  # evaluate's docstring, read through the source view
    assert "smembed.agents.lspi" in (site / "api" / "agents" / "index.html").read_text()
    assert (site / "results" / "figure1" / "figure1.png").exists()
    assert "checkpoint  timesteps" in (site / "getting-started" / "index.html").read_text()


@pytest.mark.slow
def test_the_leaderboard_page_shows_the_newest_suite_run_with_its_figures(site):
    from smembed.benchmarks.cli.readme import newest_suite

    folder = newest_suite(ROOT / "results")
    assert folder is not None
    html = (site / "leaderboard" / "index.html").read_text()
    assert "<table>" in html and "Per experiment" in html
    figures = re.findall(r'<img[^>]+src="([^"]+\.png)"', html)
    assert {Path(f).name for f in figures} >= {"iqm.png", "heatmap.png", "profiles.png"}
    for f in figures:  # each image is in the site, where the page links it
        assert (site / "leaderboard" / f).resolve().is_file(), f
    assert f"results/{folder.name}/" in figures[0]


API_PAGES = ("envs", "agents", "embedding", "benchmarks")
#: a Sphinx role left as text: ``:func:`x``` renders as ``:func:<code>x</code>``
RAW_ROLE = re.compile(r":(?:py:)?[a-z]+:(?=<code>|`)")


def _prose(html: str) -> str:
    """The page without its code blocks and with empty inline code: what shows a role on purpose."""
    html = re.sub(r"<pre\b.*?</pre>", "", html, flags=re.S)
    return re.sub(r"<code>.*?</code>", "<code></code>", html, flags=re.S)


@pytest.mark.slow
@pytest.mark.parametrize("page", API_PAGES)
def test_api_pages_show_no_raw_sphinx_roles(site, page):
    """docs/sphinx_roles.py rewrote every ``:func:``, ``:class:``, ... (there were 81, 93, 334
    and 129 on these pages before)."""
    prose = _prose((site / "api" / page / "index.html").read_text())
    left = [prose[max(0, m.start() - 60) : m.end() + 20] for m in RAW_ROLE.finditer(prose)]
    assert not left, f"{len(left)} raw roles on api/{page}: {left[:5]}"


@pytest.mark.slow
def test_api_roles_link_to_the_objects_they_name(site):
    embedding = (site / "api" / "embedding" / "index.html").read_text()
    # :func:`embedding.evaluate` (the callback's docstring): written relative to the package
    link = r'<a class="autorefs autorefs-internal"[^>]* href="#{}"[^>]*><code>{}</code></a>'
    evaluate = r"smembed\.embedding\.evaluate"
    assert re.search(link.format(evaluate, r"embedding\.evaluate"), embedding)
    # :meth:`SensorimotorEmbeddingCallback.setup`, relative to the module
    setup = r"smembed\.embedding\.callback\.SensorimotorEmbeddingCallback\.setup"
    assert re.search(link.format(setup, "setup"), embedding)
    # a constant documented by a `#:` comment is rendered, so :data:`DISTANCES` has a target
    assert 'id="smembed.embedding.distances.DISTANCES"' in embedding
    # another library's object stays code (no link to a page that is not ours)
    assert "<code>matplotlib.figure.Figure</code>" in embedding


@pytest.mark.slow
def test_api_links_point_at_anchors_that_exist(site):
    """autorefs writes the links after mkdocs' own anchor validation: check them here."""
    ids = {
        page: set(re.findall(r'\bid="([^"]+)"', (site / "api" / page / "index.html").read_text()))
        for page in API_PAGES
    }
    broken = []
    for page in API_PAGES:
        html = (site / "api" / page / "index.html").read_text()
        for href in re.findall(r'class="autorefs autorefs-internal"[^>]*href="([^"]+)"', html):
            where, _, anchor = href.partition("#")
            target = Path(where).name if where else page  # "../agents/" from api/embedding/
            if target in ids and anchor not in ids[target]:
                broken.append(f"api/{page}: {href}")
    assert not broken, broken[:10]


def test_snippets_resolve_against_the_config_folder_not_the_current_one(tmp_path, monkeypatch):
    hooks = _hooks()
    monkeypatch.chdir(tmp_path)
    config = {"mdx_configs": {"pymdownx.snippets": {"base_path": ["."], "check_paths": True}}}
    hooks._anchor_snippets(config, ROOT)
    (base,) = config["mdx_configs"]["pymdownx.snippets"]["base_path"]
    assert Path(base).resolve() == ROOT.resolve() and (Path(base) / "results").is_dir()
    hooks._anchor_snippets({"mdx_configs": {}}, ROOT)  # without the extension: nothing to do


def _hooks():
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    hooks = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(hooks)  # type: ignore[union-attr]
    return hooks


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


def _sphinx_roles(tmp_path: Path, files: dict[str, str]) -> Any:
    """Load the package ``files`` describes with griffe and docs/sphinx_roles.py, as mkdocs does."""
    griffe = pytest.importorskip("griffe")
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(textwrap.dedent(text))
    extension = {f"{ROOT / 'docs' / 'sphinx_roles.py'}:SphinxRoles": {"packages": ["pkg"]}}
    loader = griffe.GriffeLoader(
        search_paths=[str(tmp_path)],
        docstring_parser=griffe.Parser("numpy"),
        extensions=griffe.load_extensions(extension),
    )
    return loader.load("pkg")


def _ref(identifier: str, title: str) -> str:
    return f'<autoref identifier="{identifier}" optional><code>{title}</code></autoref>'


def test_sphinx_roles_resolve_as_sphinx_does_with_the_package_as_outer_scope(tmp_path):
    long_list = ", ".join(str(i) for i in range(50))
    pkg = _sphinx_roles(tmp_path, {
        "pkg/__init__.py": '''
            """Pkg: :func:`mod.helper`, :class:`~pkg.mod.Thing`, :mod:`.mod`, :func:`numpy.sum`;
            :py:func:`the helper <mod.helper>`.

            >>> x = ":func:`mod.helper`"  # a doctest line is shown as written
            """
            from pkg.mod import Thing

            __all__ = ["Thing"]
        ''',
        "pkg/mod.py": f'''
            """Mod: :class:`Other` (found by its name), :class:`sub.Other` (by its parts)."""

            #: The answer; see :func:`helper`.
            #: Second line.
            ANSWER = 42
            #: A long one.
            LONG = [{long_list}]
            UNDOCUMENTED = 1


            def helper():
                """Help: :meth:`Thing.go`, :attr:`Thing.size`, :data:`ANSWER`."""


            class Thing:
                """A thing: :meth:`go`."""

                def go(self):
                    """Go: :meth:`stop` (a sibling), :func:`helper` (the module's)."""

                def stop(self):
                    """Stop."""
        ''',
        "pkg/sub/__init__.py": "",
        "pkg/sub/deep.py": '''
            class Other:
                """Other."""
        ''',
    })  # fmt: skip
    top = pkg.docstring.value
    assert _ref("pkg.mod.helper", "mod.helper") in top  # relative to the package
    assert _ref("pkg.mod.Thing", "Thing") in top  # ~ shows the last part
    assert _ref("pkg.mod", "mod") in top  # a leading dot: found anywhere
    assert _ref("pkg.mod.helper", "the helper") in top  # the py: domain; an explicit title
    assert "`numpy.sum`" in top and ":func:" in top.split(">>>")[1]  # unresolved: code; doctest
    mod = pkg["mod"]
    assert _ref("pkg.sub.deep.Other", "Other") in mod.docstring.value
    assert _ref("pkg.sub.deep.Other", "sub.Other") in mod.docstring.value
    thing_go, answer = _ref("pkg.mod.Thing.go", "Thing.go"), _ref("pkg.mod.ANSWER", "ANSWER")
    helper = mod["helper"].docstring.value
    assert helper == f"Help: {thing_go}, `Thing.size`, {answer}."  # no Thing.size: code
    assert _ref("pkg.mod.Thing.go", "go") in mod["Thing"].docstring.value  # relative to the class
    go = mod["Thing.go"].docstring.value
    assert _ref("pkg.mod.Thing.stop", "stop") in go and _ref("pkg.mod.helper", "helper") in go
    # `#:` comments become docstrings (roles rewritten too); a long value is elided
    see = _ref("pkg.mod.helper", "helper")
    assert mod["ANSWER"].docstring.value == f"The answer; see {see}.\nSecond line."
    assert str(mod["ANSWER"].value) == "42"
    assert mod["LONG"].docstring.value == "A long one." and mod["LONG"].value == "..."
    assert mod["UNDOCUMENTED"].docstring is None


def test_sphinx_roles_leave_roles_in_fenced_code_and_two_equally_near_objects(tmp_path):
    pkg = _sphinx_roles(tmp_path, {
        "pkg/__init__.py": '''
            """Pkg: :class:`Twin` is in two modules.

            ```python
            # :func:`shown` as written
            ```
            """
        ''',
        "pkg/a.py": "class Twin:\n    '''A.'''\n",
        "pkg/b.py": "class Twin:\n    '''B.'''\n",
    })  # fmt: skip
    text = pkg.docstring.value
    assert text.startswith("Pkg: `Twin` is in two modules.")
    assert "# :func:`shown` as written" in text


#: our packages, as the docs name them (``smembed.`` may lead)
DOC_NAME = re.compile(r"(?:smembed\.)?(?:envs|agents|embedding|benchmarks)(?:\.[A-Za-z_]\w*)+")
#: what ends a file name, not an object's: ``embedding.csv``, ``embedding.png``
FILE_SUFFIXES = {"csv", "png", "jpg", "json", "md", "py", "txt", "yaml", "yml", "toml", "html"}


def _doc_names() -> list[tuple[str, str]]:
    """(file, name) for every name the docs write in inline code.

    A name is an inline code span (single backticks, one line) that is a dotted name starting with
    one of our packages (``envs.``, ``agents.``, ``embedding.``, ``benchmarks.``, ``smembed.``),
    alone or called (``envs.default_image("flower.jpg")``); not a file name (a last part in
    :data:`FILE_SUFFIXES`), a path (``benchmarks/...``) or a gymnasium id
    (``smembed.envs:GridWorld-v0``), which do not match.
    """
    names = []
    for path in [*sorted((ROOT / "docs").glob("*.md")), README]:
        for span in re.findall(r"(?<!`)`([^`\n]+)`(?!`)", path.read_text()):
            name = span.split("(", 1)[0]
            if DOC_NAME.fullmatch(name) and (span == name or span.endswith(")")):
                if name.rsplit(".", 1)[-1] not in FILE_SUFFIXES:
                    names.append((path.name, name))
    return names


def _resolve(name: str) -> object:
    """Import the longest module prefix of ``smembed.<name>``, then getattr the rest."""
    import importlib

    parts = (name if name.startswith("smembed.") else f"smembed.{name}").split(".")
    for cut in range(len(parts), 1, -1):
        module = ".".join(parts[:cut])
        try:
            obj: object = importlib.import_module(module)
        except ModuleNotFoundError as error:
            if error.name != module:  # the module exists but fails: not ours to hide
                raise
            continue
        for attribute in parts[cut:]:
            obj = getattr(obj, attribute)
        return obj
    raise ModuleNotFoundError(name)


def test_every_name_the_docs_use_resolves():
    from smembed.benchmarks import MOVED

    names = _doc_names()
    assert len(names) >= 30 and ("suite.md", "agents.WaypointOraclePolicy") in names
    unresolved = []
    for page, name in names:
        full = name if name.startswith("smembed.") else f"smembed.{name}"
        if full in MOVED:  # an old module path, named as such (it raises, naming the new one)
            continue
        try:
            obj = _resolve(name)
        except (ImportError, AttributeError) as error:
            unresolved.append(f"{page}: `{name}` ({error})")
            continue
        package, _, rest = full.removeprefix("smembed.").partition(".")
        if "." not in rest and not inspect.ismodule(obj):  # `agents.X`: exported as public
            if rest not in _resolve(package).__all__:  # type: ignore[attr-defined]
                unresolved.append(f"{page}: `{name}` (not in smembed.{package}.__all__)")
    assert not unresolved, unresolved
