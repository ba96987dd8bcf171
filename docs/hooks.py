"""MkDocs hooks (``hooks:`` in mkdocs.yml): the API reference's source view, and the figures.

**Source view.** The repository's folders ``envs/``, ``agents/``, ... install as ``smembed.envs``,
``smembed.agents``, ... through setuptools' ``package-dir`` mapping; griffe (mkdocstrings' reader)
finds packages by their folders and does not follow that mapping. :func:`on_config` therefore lays
out ``build/docs-src/smembed/`` with links to the real folders, as ``make type`` does for mypy, and
mkdocs.yml points mkdocstrings there (``paths: [build/docs-src]``).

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


@event_priority(100)  # before mkdocstrings reads anything
def on_config(config: Any) -> Any:
    """Lay out ``build/docs-src/smembed/`` (links to the repository's package folders)."""
    root = Path(config["config_file_path"]).parent
    view = root / SOURCE_VIEW / "smembed"
    view.mkdir(parents=True, exist_ok=True)
    init = view / "__init__.py"
    source = root / "smembed" / "__init__.py"
    if not init.is_symlink():
        init.unlink(missing_ok=True)
        init.symlink_to(source)
    for name, folder in PACKAGES.items():
        link = view / name
        if not link.is_symlink():
            link.symlink_to(root / folder, target_is_directory=True)
    return config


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
