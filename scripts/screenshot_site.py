"""Look at the site's leaderboard page in a real headless browser: screenshots at 1400 px width.

Builds the documentation site (``mkdocs build --strict``, unless ``--site`` names a built one),
serves it on localhost (``http.server`` on a free port, in a thread of this process), and has a
headless Chromium take PNG screenshots of the page (default: the leaderboard) at 1400 px width:

- ``<name>-top.png``: the first screen (1400 x 900), what a reader sees on arriving;
- ``<name>-full.png``: the whole page (a window ``--height`` tall, cropped at the page's end);
- ``<name>-1.png``, ``<name>-2.png``, ...: the whole page cut into screens of 1400 x 1200.

It also checks what a screenshot cannot show: every table of the page was rendered (no raw
``|---|`` rows left) and every image the page links is served. Chromium: ``/usr/bin/chromium``
(Debian: ``apt-get install -y chromium``), ``chromium-headless-shell``, or ``--browser PATH``.

Usage (docs/development.md)::

    .venv/bin/python scripts/screenshot_site.py                  # build, serve, shoot
    .venv/bin/python scripts/screenshot_site.py --site /tmp/site --out /tmp/shots
"""

from __future__ import annotations

import argparse
import functools
import html.parser
import http.server
import shutil
import subprocess
import sys
import tempfile
import threading
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WIDTH = 1400
BROWSERS = ("chromium", "chromium-browser", "chromium-headless-shell", "google-chrome")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--hide-scrollbars",
    "--virtual-time-budget=8000",  # let the theme's scripts and the images load
)


def find_browser(given: str | None) -> str:
    """Return the Chromium to run: ``given``, else the first of :data:`BROWSERS` on the PATH."""
    if given:
        if shutil.which(given) is None and not Path(given).is_file():
            raise SystemExit(f"--browser must be a Chromium executable; got {given!r}.")
        return given
    for name in BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    raise SystemExit(
        "no Chromium found (looked for " + ", ".join(BROWSERS) + "): `apt-get install -y "
        "chromium` (Debian), or pass --browser PATH."
    )


def build_site(where: Path) -> Path:
    """Build the site with ``mkdocs build --strict`` into ``where``; return it."""
    cmd = [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
           "--site-dir", str(where)]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        raise SystemExit(f"mkdocs build --strict failed:\n{done.stderr[-3000:]}")
    return where


class Server:
    """The built site on ``http://127.0.0.1:<port>/``, served from a thread."""

    def __init__(self, site: Path) -> None:
        handler = functools.partial(_Quiet, directory=str(site))
        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def __enter__(self) -> Server:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:
        pass


def shoot(browser: str, url: str, path: Path, height: int) -> Path:
    """Take one screenshot of ``url`` in a window :data:`WIDTH` x ``height``."""
    with tempfile.TemporaryDirectory() as profile:
        cmd = [browser, *FLAGS, f"--user-data-dir={profile}", f"--window-size={WIDTH},{height}",
               f"--screenshot={path}", url]  # fmt: skip
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    if done.returncode != 0 or not path.exists():
        raise SystemExit(f"{browser} took no screenshot of {url}:\n{done.stderr[-2000:]}")
    return path


def crop_to_page(path: Path) -> tuple[int, int]:
    """Cut the screenshot's blank bottom (rows of one colour at its end); return its size.

    A page longer than the window has no blank bottom: the screenshot ends at the window's
    height (raise ``--height``; Chromium draws at most 16,384 pixels).
    """
    import numpy as np
    from PIL import Image

    image = Image.open(path).convert("RGB")
    pixels = np.asarray(image)
    plain = (pixels == pixels[-1:, :1]).all(axis=(1, 2))  # rows of the last row's colour
    end = len(plain)
    while end > 1 and plain[end - 1]:
        end -= 1
    image.crop((0, 0, image.width, min(end + 40, image.height))).save(path)
    return image.width, min(end + 40, image.height)


def tiles(path: Path, stem: str, height: int = 1200) -> list[Path]:
    """Cut the full-page screenshot into screens of :data:`WIDTH` x ``height``."""
    from PIL import Image

    image = Image.open(path)
    out = []
    for i, top in enumerate(range(0, image.height, height), 1):
        tile = path.with_name(f"{stem}-{i}.png")
        image.crop((0, top, image.width, min(top + height, image.height))).save(tile)
        out.append(tile)
    return out


class _Page(html.parser.HTMLParser):
    """The images and tables of a page (what :func:`check_page` looks at)."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[str] = []
        self.tables = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "img":
            self.images += [v for k, v in attrs if k == "src" and v]
        self.tables += tag == "table"


def check_page(url: str) -> str:
    """Fetch the page: its tables rendered, its images served; return one line on it."""
    text = urllib.request.urlopen(url, timeout=30).read().decode()
    page = _Page()
    page.feed(text)
    raw = text.count("|---|")
    missing = []
    for src in page.images:
        try:
            urllib.request.urlopen(urllib.request.urljoin(url, src), timeout=30).read(1)
        except OSError:
            missing.append(src)
    if raw or missing:
        raise SystemExit(f"{url}: {raw} raw table row(s); images not served: {missing}")
    return f"{url}: {page.tables} tables, {len(page.images)} images, all served"


def main(argv: list[str] | None = None) -> int:
    """Build (or take) the site, serve it, check the page and take its screenshots."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--site", help="a built site (default: build one with mkdocs into a temp dir)")
    p.add_argument("--out", default="build/screenshots", help="folder of the screenshots")
    p.add_argument("--page", default="leaderboard/", help="the page, relative to the site root")
    p.add_argument("--browser", help="Chromium executable (default: found on the PATH)")
    p.add_argument("--height", type=int, default=16000, help="window height of the full page")
    args = p.parse_args(argv)
    browser = find_browser(args.browser)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = args.page.strip("/").replace("/", "-") or "index"
    with tempfile.TemporaryDirectory() as tmp:
        site = Path(args.site) if args.site else build_site(Path(tmp) / "site")
        with Server(site) as server:
            url = server.url + args.page
            print(check_page(url))
            shoot(browser, url, out / f"{stem}-top.png", 900)
            full = shoot(browser, url, out / f"{stem}-full.png", args.height)
    width, height = crop_to_page(full)
    if height >= args.height:
        print(f"the page is longer than --height {args.height}: {full.name} shows its first part")
    parts = tiles(full, stem)
    print(f"{browser}: {out / f'{stem}-top.png'} ({WIDTH} x 900), {full} ({width} x {height}), "
          f"{len(parts)} screens {parts[0].name}..{parts[-1].name}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
