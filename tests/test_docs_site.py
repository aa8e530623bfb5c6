"""The documentation site: built with warnings as errors into a temporary directory (about 30 s),
its index, an API page and the gallery opened in headless Chromium; no internal link, anchor or
image of the rendered DOM is broken, and a screenshot of each is not blank."""

import html
import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import numpy as np
import pytest
from PIL import Image

from .helpers import CHROMIUM, CHROMIUM_FLAGS

ROOT = Path(__file__).resolve().parents[1]
FLAGS = [*CHROMIUM_FLAGS, "--hide-scrollbars"]
PAGES = ["index.html", "api.html", "gallery.html"]

pytest.importorskip("sphinx", reason="the docs extra is not installed (pip install -e '.[docs]')")
pytest.importorskip("myst_parser", reason="the docs extra is not installed")
pytest.importorskip("myst_nb", reason="the notebooks extra is not installed")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium on this machine (apt-get install chromium)"
)


class _Links(HTMLParser):
    """Every href and src of a document, and every id it defines."""

    def __init__(self) -> None:
        super().__init__()
        self.refs: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("href", "src") and value:
                self.refs.append(value)
            elif name == "id" and value:
                self.ids.add(value)


def _parse(html: str) -> _Links:
    p = _Links()
    p.feed(html)
    return p


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    # the notebooks are executed by the CI's docs build; here only the site's links are checked
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "ANGUILLIFORM_NB_EXECUTE": "off"}
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    run = subprocess.run(
        [*cmd, str(ROOT / "docs"), str(out)], capture_output=True, text=True, env=env, timeout=300
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return out


def _chromium(profile: Path, *args: str) -> subprocess.CompletedProcess:
    for _ in range(3):  # a loaded machine can make a headless start fail: try again, not skip
        res = subprocess.run(
            [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
            capture_output=True,
            text=True,
            timeout=120,
        )
        if res.returncode == 0 and (res.stdout.strip() or "--dump-dom" not in args):
            return res
    return res


@pytest.mark.parametrize("page", PAGES)
def test_no_broken_internal_link_or_image(site, tmp_path, page):
    path = site / page
    dom = _chromium(tmp_path / "profile", "--virtual-time-budget=5000", "--dump-dom", path.as_uri())
    links = _parse(dom.stdout)
    assert "<body" in dom.stdout and links.refs, dom.stderr[-1000:]
    broken = []
    for ref in links.refs:
        url = urlsplit(ref)
        if url.scheme in ("http", "https", "mailto", "data", "javascript"):
            continue
        target = path if not url.path else (path.parent / unquote(url.path)).resolve()
        if not target.is_file():
            broken.append(ref)
        elif url.fragment and target.suffix == ".html":
            ids = links.ids if target == path else _parse(target.read_text()).ids
            if unquote(url.fragment) not in ids:
                broken.append(ref)
    assert not broken, f"{page}: broken internal links or images: {broken}"


@pytest.mark.parametrize("page", PAGES)
def test_screenshot_is_not_blank(site, tmp_path, page):
    shot = tmp_path / "shot.png"
    _chromium(
        tmp_path / "profile",
        "--window-size=1200,900",
        f"--screenshot={shot}",
        (site / page).as_uri(),
    )
    assert shot.is_file(), f"Chromium wrote no screenshot of {page}"
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.shape == (900, 1200)
    dark = (pixels < 200).mean()  # text, figures and rules against the white page
    assert dark > 0.005, f"{page}: the screenshot is blank ({100 * dark:.2f} % non-white)"
    assert pixels.std() > 5


def _text(path: Path) -> str:
    """The visible text of a page: tags dropped, entities decoded, whitespace collapsed."""
    return " ".join(html.unescape(re.sub(r"<[^>]+>", "", path.read_text())).split())


def test_the_generated_references_are_there(site):
    parameters = _text(site / "parameters.html")
    assert "body.young_modulus" in parameters and "γ̄" in parameters and "N s/m^2" in parameters
    cli = _text(site / "cli.html")
    assert "anguilliform config show" in cli and "anguilliform calibrate" in cli
    api = (site / "api.html").read_text()
    for name in ("simulate", "load_config", "open_result", "Config"):
        assert f'id="anguilliform.{name}"' in api
    gallery = (site / "gallery.html").read_text()
    assert gallery.count("<img ") >= 10 and "figcaption" in gallery
