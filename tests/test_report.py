"""The report: one markdown source, HTML by markdown-it-py, checked in headless Chromium."""

import json
import re
import subprocess

import pytest

from anguilliform.experiments.report import Report, slug
from anguilliform.experiments.reproduce import reproduce

from .helpers import CHROMIUM, CHROMIUM_FLAGS

FLAGS = CHROMIUM_FLAGS
PROBE = """<script>window.addEventListener('load', () => {
  const imgs = [...document.images];
  document.body.dataset.images = imgs.length;
  document.body.dataset.loaded = imgs.filter(i => i.complete && i.naturalWidth > 0).length;
  document.body.dataset.summaryTables = document.querySelectorAll('section.summary table').length;
});</script>"""


def test_markdown_and_html_from_one_source(tmp_path):
    doc = Report()
    doc.h(1, "Title")
    doc.toc()
    doc.h(2, "The source's claims")
    doc.p("A `code` span and **bold**.")
    doc.table(["a", "b|c"], [["1", "x|y"]])
    doc.img("f.png", "What to look for.", "alt words")
    doc.write(tmp_path, "t")
    md = (tmp_path / "report.md").read_text()
    html = (tmp_path / "report.html").read_text()
    assert "[The source's claims](#the-sources-claims)" in md
    assert '<h2 id="the-sources-claims">' in html and 'href="#the-sources-claims"' in html
    assert "<code>code</code>" in html and "`" not in html.split("<body>")[1]
    assert '<img src="f.png" alt="alt words"' in html and "Figure 1. What to look for." in html
    assert "<td>x|y</td>" in html
    assert (
        slug("Interpretations (spec §10), one at a time") == "interpretations-spec-10-one-at-a-time"
    )


@pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium on this machine (apt-get install chromium)"
)
def test_report_loads_in_headless_chromium(tmp_path):
    out = tmp_path / "rep"
    reproduce(out, jobs=1, quick=True, only=["control", "no_damping"], progress=False)
    paper = json.loads((out / "paper.json").read_text())
    assert len(paper["claims"]) == 13
    html = (out / "report.html").read_text()
    probe = out / "probe.html"
    probe.write_text(html.replace("</body>", PROBE + "</body>"))
    for _ in range(3):  # a loaded machine can make a headless start fail: try again, not skip
        dom = subprocess.run(
            [CHROMIUM, *FLAGS, "--virtual-time-budget=20000", "--dump-dom", probe.as_uri()],
            capture_output=True,
            text=True,
            timeout=120,
        ).stdout
        body = re.search(r"<body([^>]*)>", dom)
        if body:
            break
    assert body, dom[:500]
    attrs = dict(re.findall(r'data-([\w-]+)="(\d+)"', body.group(1)))
    n_img = len(re.findall(r"<img ", html))
    assert int(attrs["images"]) == n_img > 3
    assert attrs["loaded"] == attrs["images"], "some figures did not load"
    assert int(attrs["summary-tables"]) == 1
    for tag in re.findall(r"<img [^>]*>", html):  # every figure has alt text
        assert re.search(r'alt="[^"]{10,}"', tag), tag
