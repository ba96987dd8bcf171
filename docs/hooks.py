"""MkDocs hooks (``hooks:`` in mkdocs.yml): the API reference's source view, and the figures.

**Source view.** The repository's folders ``envs/``, ``agents/``, ... install as ``smembed.envs``,
``smembed.agents``, ... through setuptools' ``package-dir`` mapping; griffe (mkdocstrings' reader)
finds packages by their folders and does not follow that mapping. :func:`on_config` therefore lays
out ``build/docs-src/smembed/`` with links to the real folders, as ``make type`` does for mypy, and
mkdocs.yml points mkdocstrings there (``paths: [build/docs-src]``).

**Pages written beside this site's own** (other parts of the project each document themselves in
a page of their own): :data:`LATER_PAGES` puts each one into the nav, after the page it belongs
with, as soon as it exists, so that a new page is listed without an edit of mkdocs.yml.

**Figures.**
``results/`` is written by ``smembed reproduce`` and lives beside ``docs/``, so that the README
and the summaries show the same PNGs. The generated Results page links them as
``../results/<name>/<figure>.png`` (which also works when the page is read on GitHub); this hook
adds those files to the site as ``results/...`` and rewrites the links to match, so a missing
figure still fails ``mkdocs build --strict``.
"""

from __future__ import annotations

import posixpath
from pathlib import Path
from typing import Any

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File, Files

#: import package -> folder of the repository (pyproject.toml's [tool.setuptools.package-dir])
PACKAGES = {name: name for name in ("envs", "agents", "embedding", "benchmarks")}
SOURCE_VIEW = Path("build") / "docs-src"
#: page -> (title in the nav, title of the nav entry it follows)
LATER_PAGES = {
    "zoo.md": ("rl-baselines3-zoo", "Tutorial"),
    "adapting.md": ("Adapting your environment", "Environments"),
    "roving-eye.md": ("RovingEye in depth", "Environments"),
    "measures.md": ("Measures", "Measuring a policy"),
    "baselines.md": ("Baselines", "Measuring a policy"),
    "scale.md": ("Scale: landmark MDS", "Trajectory distances"),
    "suite.md": ("The geometry suite", "Reproduction results"),
    "reliability.md": ("Reliability and security", "Extending"),
}


@event_priority(100)  # before mkdocstrings reads anything
def on_config(config: Any) -> Any:
    """Lay out ``build/docs-src/smembed/`` (links to the repository's package folders).

    Also anchor ``pymdownx.snippets``' ``base_path`` at the folder of ``mkdocs.yml``: the
    extension resolves it against the current folder, so ``mkdocs build -f path/mkdocs.yml``
    from elsewhere would not find ``results/...`` (:func:`_anchor_snippets`).
    """
    root = Path(config["config_file_path"]).parent
    _anchor_snippets(config, root)
    view = root / SOURCE_VIEW / "smembed"
    view.mkdir(parents=True, exist_ok=True)
    for source in sorted((root / "smembed").glob("*.py")):  # __init__.py and its helpers
        link = view / source.name
        if not link.is_symlink():
            link.unlink(missing_ok=True)
            link.symlink_to(source)
    for name, folder in PACKAGES.items():
        link = view / name
        if not link.is_symlink():
            link.symlink_to(root / folder, target_is_directory=True)
    _add_later_pages(config["nav"], Path(config["docs_dir"]))
    return config


def _anchor_snippets(config: Any, root: Path) -> None:
    """Make every relative ``base_path`` of ``pymdownx.snippets`` relative to ``root``."""
    snippets = config["mdx_configs"].get("pymdownx.snippets")
    if snippets is not None:
        snippets["base_path"] = [str(root / p) for p in snippets.get("base_path", ["."])]


def _add_later_pages(nav: list[Any], docs: Path) -> None:
    """Insert each existing page of :data:`LATER_PAGES` that the nav lacks after its neighbour."""
    listed = {v for e in nav if isinstance(e, dict) for v in e.values() if isinstance(v, str)}
    added: set[str] = set()
    for page, (title, after) in LATER_PAGES.items():
        if page in listed or not (docs / page).exists():
            continue
        titles = [next(iter(e)) if isinstance(e, dict) else e for e in nav]
        at = titles.index(after) + 1 if after in titles else len(nav)
        while at < len(nav) and titles[at] in added:  # keep LATER_PAGES' order
            at += 1
        nav.insert(at, {title: page})
        added.add(title)


def on_files(files: Files, config: Any) -> Files:
    """Add ``results/**/*.png`` to the site's files."""
    root = Path(config["config_file_path"]).parent
    for png in sorted((root / "results").rglob("*.png")):
        files.append(
            File(
                png.relative_to(root).as_posix(),
                src_dir=str(root),
                dest_dir=config["site_dir"],
                use_directory_urls=config["use_directory_urls"],
            )
        )
    return files


def on_page_markdown(markdown: str, page: Any, config: Any, files: Files) -> str:
    """Point ``../results/`` links (relative to the repository's docs/) at the site's copy."""
    here = posixpath.dirname(page.file.src_uri)
    return markdown.replace("](../results/", f"]({posixpath.relpath('results', here or '.')}/")
