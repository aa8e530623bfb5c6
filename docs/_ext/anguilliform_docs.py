"""Sphinx extension: the pages generated from the code at build time.

- ``parameters.md``: the parameter reference, one table per configuration section, from
  :func:`anguilliform.config.symbols.parameter_rows` (key, paper symbol, unit, default, range,
  description), appended to the page's hand-written introduction;
- ``api.md``: one autodoc entry per public name of ``anguilliform.__all__``;
- ``cli.md``: the command-line reference, by typer's own markdown generation (``typer ... utils
  docs``; typer vendors its click, which sphinx-click does not recognise).
"""

from __future__ import annotations

import importlib
import inspect
from typing import Any

import typer
import typer.cli
import typer.main

import anguilliform
from anguilliform.cli import app
from anguilliform.config.sections import SECTIONS
from anguilliform.config.symbols import parameter_rows


def _cell(text: object) -> str:
    """A markdown table cell: pipes escaped, empty as a dash."""
    s = str(text).replace("|", "\\|")
    return s if s else "–"


def _default(value: Any) -> str:
    if value is None:
        return "absent"
    if isinstance(value, bool):
        return "true" if value else "false"
    return f"`{value!r}`" if isinstance(value, str) else f"`{value}`"


def parameters_markdown() -> str:
    """The parameter reference: a heading and a table per section."""
    rows = list(parameter_rows())
    lines: list[str] = []
    for section, model in SECTIONS.items():
        doc = inspect.cleandoc(model.__doc__ or "").splitlines()[0]
        lines += ["", f"## `[{section}]`", "", doc, ""]
        lines += [
            "| key | symbol | unit | default | allowed | description |",
            "|---|---|---|---|---|---|",
        ]
        for r in rows:
            if r.key.split(".")[0] == section:
                cells = [
                    f"`{r.key}`",
                    r.symbol,
                    r.unit,
                    _default(r.default),
                    r.allowed,
                    r.description,
                ]
                lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


def _attribute_doc(name: str) -> list[str]:
    """The ``#:`` comment of a public constant in the module it is imported from."""
    from sphinx.pycode import ModuleAnalyzer

    module = importlib.import_module(anguilliform._LAZY[name], "anguilliform").__name__
    return list(ModuleAnalyzer.for_module(module).find_attr_docs().get(("", name), []))


def api_markdown() -> str:
    """One autodoc directive per public name, in ``__all__``'s order (reStructuredText: autodoc
    writes reST, which MyST reads only inside ``eval-rst``): classes with their documented
    members, the ``sweep`` module with its functions, constants as data."""
    lines = ["", "```{eval-rst}"]
    for name in anguilliform.__all__:
        if name.startswith("__"):
            continue
        obj = getattr(anguilliform, name)
        if inspect.ismodule(obj):
            lines += [f".. automodule:: anguilliform.{name}", "   :members:", ""]
        elif inspect.isclass(obj):
            lines += [f".. autoclass:: anguilliform.{name}", "   :members:", ""]
        elif callable(obj):
            lines += [f".. autofunction:: anguilliform.{name}", ""]
        else:  # a constant: its ``#:`` comment where it is defined
            lines += [f".. py:data:: anguilliform.{name}", ""]
            lines += [f"   {line}" for line in _attribute_doc(name)] + [""]
    return "\n".join([*lines, "```"]) + "\n"


def cli_markdown() -> str:
    """Every command and group of the typer application, its usage, arguments and options."""
    command = typer.main.get_command(app)
    ctx = typer.Context(command, info_name="anguilliform")
    text = typer.cli.get_docs_for_click(
        obj=command, ctx=ctx, name="anguilliform", indent=1, title="`anguilliform`"
    )
    return "\n" + text.strip() + "\n"


GENERATED = {"parameters": parameters_markdown, "api": api_markdown, "cli": cli_markdown}


def _source_read(app: Any, docname: str, source: list[str]) -> None:
    if docname in GENERATED:
        source[0] += GENERATED[docname]()


def setup(app: Any) -> dict[str, Any]:
    app.connect("source-read", _source_read)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
