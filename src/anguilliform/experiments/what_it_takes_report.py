"""What would it take: running the changes (:func:`what_would_it_take`, on the sweep engine) and
the report written from their journal (:func:`takes_report`: ``what_would_it_take.{md,json,csv,
png}``). The changes and their analysis are :mod:`.what_it_takes`."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._version import provenance
from .what_it_takes import change_points, claim_distance, takes_table

__all__ = ["markdown", "takes_report", "takes_section", "what_would_it_take"]


def what_would_it_take(
    out: Path,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    limit: int | None = None,
) -> dict[str, int]:
    """Run (or resume) every change into ``out`` and write the report; returns the sweep counts.
    ``limit``: only the first ``limit`` changes (the defaults first)."""
    from .readings.search import sweep_readings

    points = [p for _, _, p in change_points()][:limit]
    counts = sweep_readings(
        "what-would-it-take", points, out, jobs=jobs, scheduler=scheduler, progress=progress
    )
    takes_report(out)
    return counts


# ---- the report ------------------------------------------------------------------------------


def takes_report(out: Path) -> dict[str, Any]:
    """Write ``what_would_it_take.{md,json,csv,png}`` from ``out``'s journal; returns the table."""
    from ..viz._save import save_png
    from ..viz.what_it_takes import plot_what_it_takes
    from .sweep import Journal

    rows = list(Journal(out).rows.values())
    tab = takes_table(rows)
    write_text_atomic(
        out / "what_would_it_take.json",
        json.dumps({**provenance(), **tab}, indent=1, ensure_ascii=False, default=float),
    )
    ok = [ch for ch in tab["changes"] if "cells" in ch]
    missing = [f"{ch['label']} ({ch['status']})" for ch in tab["changes"] if "cells" not in ch]
    cols = tab["columns"]
    dist = np.array([[ch["cells"][c]["distance"] for c in cols] for ch in ok])
    within = np.array([[ch["cells"][c]["within"] for c in cols] for ch in ok])
    text = [[_cell_text(ch["cells"][c]) for c in cols] for ch in ok]
    fig = plot_what_it_takes(
        [f"{ch['label']}  (c_ζ {ch['curvature_gain']:.3g})" for ch in ok],
        [c.replace(" ", "\n", 1) for c in cols],
        dist,
        text,
        within,
        "Not shown, no result: " + ", ".join(missing) + "." if missing else "",
    )
    save_png(fig, out / "what_would_it_take.png", dpi=110)
    csv = ["change,kind,curvature_gain," + ",".join(cols) + ",gained,lost,further"]
    for ch in ok:
        vals = [
            "" if ch["cells"][c]["value"] is None else f"{ch['cells'][c]['value']:.4f}"
            for c in cols
        ]
        csv.append(
            f'"{ch["label"]}",{ch["kind"]},{ch["curvature_gain"]:.6g},'
            + ",".join(vals)
            + f",{' '.join(ch['gained'])},{' '.join(ch['lost'])},{' '.join(ch['further'])}"
        )
    write_text_atomic(out / "what_would_it_take.csv", "\n".join(csv) + "\n")
    write_text_atomic(out / "what_would_it_take.md", markdown(tab))
    return tab


def _md(text: str) -> str:
    """Text for a markdown table cell (a "|" would end the cell)."""
    return text.replace("|", "\\|")


def _cell_text(cell: dict[str, Any]) -> str:
    if cell["value"] is None:
        return "holds" if cell["within"] else "fails"
    return f"{cell['value']:.3f}"


def markdown(tab: dict[str, Any]) -> str:
    """The report: the changes × claims table, what each costs, each target's best changes."""
    cols = tab["columns"]
    lines = [
        "# What would it take\n",
        "Written by `anguilliform what-would-it-take -o DIR` (DIR/what_would_it_take.md; "
        "docs/reproduction.md, *What would it take*). Each change is applied to every experiment at once and **recalibrated** (c_ζ root-found "
        "so that its control ratio is 0.78). A measurement: nothing is promoted to the defaults. "
        "Values under the default analysis; **bold**: within the claim's tolerance (or the "
        "criterion holds). *gained* / *lost*: predictions whose strict verdict becomes / stops "
        "being `reproduced` against the defaults; *further*: predictions it takes at least half a "
        "tolerance further from the published value (or whose criterion it breaks), its cost.\n",
        "| change | c_ζ | " + " | ".join(cols) + " | gained | lost | further |",
        "|" + "---|" * (len(cols) + 5),
    ]
    ref = tab["reference"]["cells"]
    published = [
        "criterion" if ref[c]["published"] is None else f"{ref[c]['published']:g}" for c in cols
    ]
    lines.append("| *published* | – | " + " | ".join(published) + " | | | |")
    for ch in tab["changes"]:
        if "cells" not in ch:
            lines.append(f"| {_md(ch['label'])} | {ch['status']} |" + " – |" * (len(cols) + 3))
            continue
        vals = []
        for c in cols:
            t = _cell_text(ch["cells"][c])
            vals.append(f"**{t}**" if ch["cells"][c]["within"] else t)
        lines.append(
            f"| {_md(ch['label'])} | {ch['curvature_gain']:.3g} | "
            + " | ".join(vals)
            + f" | {', '.join(ch['gained']) or '–'} | {', '.join(ch['lost']) or '–'} | "
            + f"{', '.join(ch['further']) or '–'} |"
        )
    lines += [
        "",
        "![Heat map: rows the changes, columns the claims' numbers and criteria; cells coloured "
        "by the signed distance to the published value in tolerances, framed where within the "
        "tolerance](what_would_it_take.png)\n",
        "*The changes (rows, each recalibrated) against the predictions (columns: each number and "
        "criterion of P2–P13; P1, the calibration target, is met by every row). Colour: (model − "
        "published) / tolerance under the default analysis, blue below and red above the "
        "published value; framed and bold: within the tolerance; grey: a qualitative criterion.*",
        "",
        "## Each claim not reproduced by the default analysis\n",
    ]
    lines += _target_lines(tab)
    lines += _conflict_lines(tab)
    return "\n".join(lines) + "\n"


def _target_lines(tab: dict[str, Any]) -> list[str]:
    """One line per claim the defaults miss: the changes that reach it (and their cost), the
    closest others."""
    lines: list[str] = []
    ref = tab["reference"]["cells"]
    for c, moves in tab["targets"].items():
        d0 = claim_distance(ref, c)
        cost = {ch["label"]: ch.get("further") or [] for ch in tab["changes"]}
        reach = [
            f"*{m['change']}*"
            + (f" (further: {', '.join(cost[m['change']])})" if cost[m["change"]] else "")
            for m in moves
            if m["reached"] == "reproduced"
        ]
        closer = [
            f"{m['change']} ({m['distance']:.2f})"
            for m in moves
            if m["reached"] != "reproduced" and math.isfinite(m["distance"]) and m["distance"] < d0
        ][:3]
        where = f"{d0:.2f} tolerances away under the defaults" if math.isfinite(d0) else "fails"
        lines.append(
            f"- **{c}** ({where}): reproduced by "
            + (", ".join(reach) if reach else "no change")
            + ("; closer: " + ", ".join(closer) if closer else "")
            + "."
        )
    return lines


def _conflict_lines(tab: dict[str, Any]) -> list[str]:
    """The table of the pairs of claims that pull against each other."""
    lines = [
        "",
        "## Claims that pull against each other\n",
        "A pair pulls against each other under a change that takes one claim at least half a "
        "tolerance closer to its published value and the other at least half a tolerance "
        "further away; it moves together under one that takes both closer. Pairs by the number "
        "of changes that pull them apart:\n",
        "| claims | apart (changes) | together (changes) |",
        "|---|---|---|",
    ]
    for k in sorted(tab["conflicts"], key=lambda k: (-len(k["against"]), k["claims"])):
        a, b = k["claims"]
        lines.append(
            f"| **{a} vs {b}** | {len(k['against'])}: {_md(', '.join(k['against']))} | "
            f"{len(k['together'])}"
            + (f": {_md(', '.join(k['together']))}" if k["together"] else "")
            + " |"
        )
    if not tab["conflicts"]:
        lines.append("| none among these changes | – | – |")
    return lines


def takes_section(doc: Any, out: Path, sub: str = "what-would-it-take") -> None:
    """The reproduction report's *What would it take*: from ``out/sub/what_would_it_take.json``
    when ``anguilliform what-would-it-take -o out/sub`` has been run (its version named), else how
    to make it. ``doc``: a :class:`anguilliform.experiments.report.Report`."""
    doc.h(2, "What would it take")
    path = out / sub / "what_would_it_take.json"
    if not path.exists():
        doc.p(
            "Not measured here: `anguilliform what-would-it-take -o "
            f"{out / sub}` runs every §10 reading alone, one-parameter changes and the readings "
            "search's best readings, each recalibrated, against every claim, and this section "
            "then shows its table (docs/reproduction.md, *What would it take*)."
        )
        return
    tab = json.loads(path.read_text())
    doc.p(
        f"From `anguilliform what-would-it-take -o {out / sub}` (anguilliform "
        f"{tab.get('anguilliform_version')}; its full table in `{sub}/what_would_it_take.md`). "
        "Each change recalibrated; a measurement, nothing promoted to the defaults."
    )
    doc.p("\n".join(_target_lines(tab)))
    pairs = sorted(tab["conflicts"], key=lambda k: (-len(k["against"]), k["claims"]))[:5]
    if pairs:
        doc.p(
            "**Claims that pull against each other** (changes that take one at least half a "
            "tolerance closer and the other at least half a tolerance further): "
            + "; ".join(
                f"{k['claims'][0]} vs {k['claims'][1]} ({len(k['against'])} apart, "
                f"{len(k['together'])} together)"
                for k in pairs
            )
            + "."
        )
    if (out / sub / "what_would_it_take.png").exists():
        doc.img(
            f"{sub}/what_would_it_take.png",
            "The changes (rows, each recalibrated) against every number and criterion of the "
            "predictions. Look along a column for the rows that turn it white and framed (within "
            "the tolerance), and along those rows for what turns dark (the cost).",
            "Heat map of changes against claims, coloured by the signed distance to the "
            "published value in tolerances.",
        )
