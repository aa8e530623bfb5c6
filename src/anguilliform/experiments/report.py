"""A report written once, as markdown, and rendered to HTML by a markdown library (markdown-it-py).

:class:`Report` collects markdown blocks (headings, paragraphs, tables, figures with a caption and
alt text, code). ``write`` saves ``report.md`` and renders the same text to ``report.html`` with a
stylesheet for reading on screen and on paper. Headings get GitHub-style ids, so the contents list
links work in both files.
"""

from __future__ import annotations

import html
import re
from pathlib import Path
from typing import Any

from .._io import write_text_atomic

__all__ = ["Report", "save_figure", "slug"]

STYLE = """
:root { --fg: #1b1b1b; --muted: #555; --rule: #d0d0d0; --accent: #0b5394; --bg-alt: #f6f7f9; }
body { font: 16px/1.5 -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif;
       color: var(--fg); max-width: 62rem; margin: 2rem auto; padding: 0 1.25rem; }
h1 { font-size: 1.7rem; margin-bottom: .3rem; }
h2 { font-size: 1.3rem; margin-top: 2.2rem; border-bottom: 1px solid var(--rule); padding-bottom: .2rem; }
h3 { font-size: 1.1rem; margin-top: 1.6rem; }
a { color: var(--accent); }
p, li { max-width: 52rem; }
code { font: .88em/1.3 ui-monospace, Menlo, Consolas, monospace; background: var(--bg-alt);
       padding: 0 .2em; border-radius: 3px; }
pre { background: var(--bg-alt); padding: .7rem; overflow-x: auto; font-size: .85rem; }
pre code { background: none; padding: 0; }
table { border-collapse: collapse; margin: .8rem 0 1.2rem; font-size: .86rem;
        font-variant-numeric: tabular-nums; display: block; overflow-x: auto; }
th, td { border: 1px solid var(--rule); padding: .25rem .55rem; text-align: left; vertical-align: top; }
th { background: var(--bg-alt); }
tbody tr:nth-child(even) { background: #fbfbfc; }
img { max-width: 100%; height: auto; display: block; margin: 1rem auto .3rem; }
p:has(> img) + p > em:only-child { display: block; color: var(--muted); font-size: .9rem;
                                   margin-bottom: 1.4rem; }
blockquote { border-left: 4px solid var(--accent); margin: 1rem 0; padding: .3rem 1rem;
             background: var(--bg-alt); }
.summary { border: 1px solid var(--rule); padding: .2rem 1.2rem 1rem; border-radius: 6px; }
.summary img { max-width: 30rem; }
@media print {
  body { max-width: none; margin: 0; font-size: 10.5pt; }
  a { color: inherit; text-decoration: none; }
  h2 { break-before: auto; break-after: avoid; }
  table, img, pre { break-inside: avoid; }
  nav.toc { display: none; }
}
"""


def slug(text: str) -> str:
    """GitHub's heading anchor: lower case, punctuation dropped, spaces to hyphens."""
    s = text.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


class Report:
    """Markdown blocks; ``write`` renders report.md and report.html from the same text."""

    def __init__(self) -> None:
        self.blocks: list[str] = []
        self._toc_at: int | None = None
        self._summary: tuple[int, int] | None = None
        self._figure_no = 0

    # --- blocks ---
    def h(self, level: int, text: str) -> None:
        self.blocks.append(f"{'#' * level} {text}\n")

    def p(self, text: str) -> None:
        self.blocks.append(text + "\n")

    def table(self, header: list[str], rows: list[list[str]]) -> None:
        def cell(x: str) -> str:
            return str(x).replace("|", "\\|").replace("\n", " ")

        lines = ["| " + " | ".join(cell(x) for x in header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(cell(x) for x in r) + " |" for r in rows]
        self.blocks.append("\n".join(lines) + "\n")

    def img(self, rel: str, caption: str, alt: str | None = None) -> None:
        """A figure: the image with alt text, then a numbered caption saying what to look for."""
        self._figure_no += 1
        alt_text = (alt or caption).replace("[", "(").replace("]", ")").replace("\n", " ")
        self.blocks.append(f"![{alt_text}]({rel})\n\n*Figure {self._figure_no}. {caption}*\n")

    def code(self, text: str, lang: str = "") -> None:
        self.blocks.append(f"```{lang}\n{text.rstrip()}\n```\n")

    def toc(self) -> None:
        """Mark where the contents list (of the level-2 headings that follow) goes."""
        self._toc_at = len(self.blocks)

    def begin_summary(self) -> None:
        self._summary = (len(self.blocks), -1)

    def end_summary(self) -> None:
        if self._summary is not None:
            self._summary = (self._summary[0], len(self.blocks))

    # --- output ---
    def markdown(self) -> str:
        blocks = list(self.blocks)
        if self._toc_at is not None:
            heads = [b[3:].strip() for b in blocks[self._toc_at :] if b.startswith("## ")]
            toc = "**Contents**\n\n" + "\n".join(f"- [{t}](#{slug(t)})" for t in heads) + "\n"
            blocks.insert(self._toc_at, toc)
        return "\n".join(blocks)

    def html(self, title: str) -> str:
        from markdown_it import MarkdownIt

        md = MarkdownIt("commonmark", {"html": False, "typographer": False}).enable("table")
        blocks = list(self.blocks)
        body_parts = []
        toc_at = self._toc_at
        s0, s1 = self._summary if self._summary else (-1, -1)
        heads = [b[3:].strip() for b in blocks[toc_at:] if b.startswith("## ")] if toc_at else []
        for i, b in enumerate(blocks):
            if i == toc_at:
                items = "".join(
                    f'<li><a href="#{slug(t)}">{html.escape(t)}</a></li>' for t in heads
                )
                body_parts.append(
                    f'<nav class="toc"><strong>Contents</strong><ul>{items}</ul></nav>'
                )
            if i == s0:
                body_parts.append('<section class="summary" id="summary">')
            body_parts.append(_with_ids(md.render(b)))
            if i == s1 - 1:
                body_parts.append("</section>")
        return (
            "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{html.escape(title)}</title><style>{STYLE}</style></head>\n<body>\n"
            + "\n".join(body_parts)
            + "\n</body></html>\n"
        )

    def write(self, out: Path, title: str) -> None:
        write_text_atomic(out / "report.md", self.markdown())
        write_text_atomic(out / "report.html", self.html(title))


def save_figure(
    doc: Report, figs: Path, fig: Any, name: str, caption: str, alt: str | None = None
) -> None:
    """Write ``figs/name.png``, close the figure, and link it in the report (caption, alt text)."""
    from ..viz._save import save_png

    save_png(fig, figs / f"{name}.png", dpi=110)
    doc.img(f"figures/{name}.png", caption, alt)


def _with_ids(rendered: str) -> str:
    """Give each rendered heading the id GitHub would give it."""

    def repl(m: re.Match[str]) -> str:
        text = re.sub(r"<[^>]+>", "", m.group(2))
        return f'<h{m.group(1)} id="{slug(html.unescape(text))}">{m.group(2)}</h{m.group(1)}>'

    return re.sub(r"<h([1-6])>(.*?)</h\1>", repl, rendered, flags=re.S)
