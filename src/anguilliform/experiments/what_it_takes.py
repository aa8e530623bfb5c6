"""What would it take: the changes that move each unreproduced claim towards its published value,
and what each costs the other claims. A measurement: nothing here changes the defaults.

Every change is a reading of the source applied to all experiments at once and recalibrated on
its own (:func:`anguilliform.experiments.readings.run_reading`: c_ζ root-found so that the
control ratio is 0.78, then every experiment the claims need). The changes (:func:`change_points`): the
defaults (the reference), each §10 reading alone, each continuous axis of the readings search at
the ends of its range, and the search's three best readings (the shipped overlays, several
parameters each). They run on the sweep engine (resumable from ``DIR/journal.jsonl``); the report
(``what_would_it_take.md``, ``.json``, ``.csv``, ``.png``) is rebuilt from the journal.

The distance of a claim to its published value is (model − published) / tolerance under the
default analysis (:mod:`.claims`), for each number of the claim; a qualitative criterion holds or
fails. A claim is reached by a change when its strict verdict under it is ``reproduced``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._version import provenance
from .claims import PREDICTIONS
from .readings import CATEGORICAL, CONTINUOUS, DISCRETE, list_readings, load_reading
from .verdicts import strict_verdict

__all__ = [
    "ONE_PARAMETER",
    "SHIPPED",
    "change_points",
    "markdown",
    "takes_report",
    "takes_table",
    "what_would_it_take",
]

#: One-parameter changes along the readings search's continuous axes (label, axis, value).
ONE_PARAMETER: tuple[tuple[str, str, float], ...] = (
    ("strain scale 0.4", "strain_scale", 0.4),
    ("strain scale 1.5", "strain_scale", 1.5),
    ("c_T 2.0", "tangential_coefficient", 2.0),
    ("γ̄ × 0.2 (10 N s/m²)", "damping_factor", 0.2),
    ("γ̄ × 5 (250 N s/m²)", "damping_factor", 5.0),
)
#: Short column names of the claims' parts.
SHORT = {
    "swimming speed": "U",
    "curvature wave speed": "c_κ",
    "ratio": "ratio",
    "rostral lags": "lags",
}
#: The search's best readings shipped as overlays.
SHIPPED = ("best_fit", "fit_2", "fit_3")


def _overlay_point(name: str) -> dict[str, float]:
    """A shipped overlay as a design point of the readings search (its c_ζ left out: every
    change is recalibrated)."""
    over = load_reading(name)
    pt: dict[str, float] = {}
    for key, v in over.items():
        if key == "muscle.curvature_gain":
            continue
        if key == "body.damping_factor":
            pt["reading.damping_factor"] = float(v)
            continue
        cat = [(a, on) for a, (k, _, on) in CATEGORICAL.items() if k == key]
        cont = [a for a, c in CONTINUOUS.items() if c[0] == key]
        if cat:
            pt[f"reading.{cat[0][0]}"] = float(v == cat[0][1])
        elif cont:
            pt[f"reading.{cont[0]}"] = float(v)
        else:
            raise ValueError(f"reading {name!r}: key {key} is not an axis of the readings search")
    return pt


def change_points() -> list[tuple[str, str, dict[str, float]]]:
    """Every change as (label, kind, design point); the point's ``reading.id`` is its index."""
    out: list[tuple[str, str, dict[str, float]]] = [("defaults", "reference", {})]
    out += [(label, "§10 reading", {f"reading.{a}": v}) for label, (a, v) in DISCRETE.items()]
    out += [(label, "one parameter", {f"reading.{a}": v}) for label, a, v in ONE_PARAMETER]
    shipped = [n for n in SHIPPED if n in list_readings()]
    out += [(f"{n} (fitted)", "search's best", _overlay_point(n)) for n in shipped]
    return [(lab, kind, {**p, "reading.id": float(i)}) for i, (lab, kind, p) in enumerate(out)]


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
    from .readings import run_reading
    from .sweep import SweepSpec, run_sweep

    points = [p for _, _, p in change_points()][:limit]
    spec = SweepSpec(
        name="what-would-it-take",
        base="control",
        design="points",
        parameters={},
        points_list=points,
        meta_prefix="reading.",
    )
    counts = run_sweep(
        spec, out, jobs=jobs, scheduler=scheduler, progress=progress, runner=run_reading
    )
    takes_report(out)
    return counts


# ---- the table -------------------------------------------------------------------------------


def _cells(records: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Column -> {distance, value, within, claim}: one column per number of a prediction (its
    claim id, with the label when the claim has several) and per qualitative criterion."""
    cells: dict[str, dict[str, Any]] = {}
    for r in records:
        if r["id"] not in PREDICTIONS:
            continue
        multi = len(r["parts"]) > 1
        for p in r["parts"]:
            col = r["id"] + (f" {SHORT.get(p['label'], p['label'])}" if multi else "")
            if p["kind"] == "quantitative" and "value" in p:
                d = (p["value"] - p["published"]) / p["tolerance"]
                cells[col] = {
                    "distance": d,
                    "value": p["value"],
                    "published": p["published"],
                    "within": abs(d) <= 1 + 1e-9,
                }
            else:
                cells[col] = {
                    "distance": math.nan,
                    "value": None,
                    "published": None,
                    "within": bool(p["passed"]),
                }
            cells[col]["claim"] = r["id"]
    return cells


def takes_table(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The analysis of the journal rows (one per change, run by :func:`what_would_it_take`).

    Returns ``{"columns", "changes": [{label, kind, status, curvature_gain, cells, verdicts,
    gained, lost}], "targets": {claim: [{change, distance, reached}...] best first},
    "conflicts": [...]}``. ``gained``/``lost``: predictions whose strict verdict becomes / stops
    being ``reproduced`` against the defaults; ``further``: those taken at least half a
    tolerance further from the published value (or whose criterion breaks)."""
    by_id = {int(r["point"].get("reading.id", -1)): r for r in rows}
    ref = by_id.get(0)
    if ref is None or ref["status"] != "ok":
        raise ValueError("what-would-it-take: the defaults (change 0) have no result")
    ref_v = {r["id"]: strict_verdict(r) for r in ref["records"]}
    ref_cells = _cells(ref["records"])
    columns = list(ref_cells)
    changes = []
    for i, (label, kind, _) in enumerate(change_points()):
        row = by_id.get(i)
        ch: dict[str, Any] = {"label": label, "kind": kind, "status": "not run"}
        if row is not None:
            ch["status"] = row["status"]
        if row is not None and row["status"] == "ok":
            v = {r["id"]: strict_verdict(r) for r in row["records"]}
            ch.update(
                curvature_gain=row["metrics"]["curvature_gain"],
                cells=_cells(row["records"]),
                verdicts=v,
                gained=[
                    c for c in PREDICTIONS if v[c] == "reproduced" and ref_v[c] != "reproduced"
                ],
                lost=[c for c in PREDICTIONS if ref_v[c] == "reproduced" and v[c] != "reproduced"],
            )
            ch["further"] = _further(ref_cells, ch["cells"])
        elif row is not None:
            ch["error"] = row.get("error", "")
        changes.append(ch)
    targets: dict[str, list[dict[str, Any]]] = {}
    for c in PREDICTIONS:
        if ref_v[c] == "reproduced":
            continue
        cols = [k for k in columns if ref_cells[k]["claim"] == c]
        moves = []
        for ch in changes[1:]:
            if "cells" not in ch:
                continue
            d = max((abs(ch["cells"][k]["distance"]) for k in cols), default=math.nan)
            moves.append({"change": ch["label"], "distance": d, "reached": ch["verdicts"][c]})
        moves.sort(key=lambda m: (m["reached"] != "reproduced", _nan_last(m["distance"])))
        targets[c] = moves
    return {
        "columns": columns,
        "reference": {"cells": ref_cells, "verdicts": ref_v},
        "changes": changes,
        "targets": targets,
        "conflicts": _conflicts(ref_cells, changes, list(targets)),
    }


def _further(ref: dict[str, dict[str, Any]], cells: dict[str, dict[str, Any]]) -> list[str]:
    """Predictions a change takes at least half a tolerance further from the published value
    (or whose criterion it breaks): what it costs the other claims."""
    out = []
    for c in PREDICTIONS:
        d0, d1 = _claim_distance(ref, c), _claim_distance(cells, c)
        broke = any(
            ref[k]["within"] and not cells[k]["within"]
            for k in ref
            if ref[k]["claim"] == c and ref[k]["value"] is None
        )
        if broke or (math.isfinite(d0) and math.isfinite(d1) and d1 - d0 >= 0.5):
            out.append(c)
    return out


def _nan_last(x: float) -> float:
    return math.inf if not math.isfinite(x) else x


def _claim_distance(cells: dict[str, dict[str, Any]], claim: str) -> float:
    ds = [abs(c["distance"]) for c in cells.values() if c["claim"] == claim]
    ds = [d for d in ds if math.isfinite(d)]
    return max(ds) if ds else math.nan


def _conflicts(
    ref: dict[str, dict[str, Any]], changes: list[dict[str, Any]], targets: list[str]
) -> list[dict[str, Any]]:
    """Pairs of unreproduced claims that pull against each other: changes that bring one at least
    half a tolerance closer while taking the other half a tolerance further away."""
    out = []
    for a_i, a in enumerate(targets):
        for b in targets[a_i + 1 :]:
            da0, db0 = _claim_distance(ref, a), _claim_distance(ref, b)
            if not (math.isfinite(da0) and math.isfinite(db0)):
                continue
            against, along = [], []
            for ch in changes[1:]:
                if "cells" not in ch:
                    continue
                da = _claim_distance(ch["cells"], a) - da0
                db = _claim_distance(ch["cells"], b) - db0
                if (da <= -0.5 and db >= 0.5) or (db <= -0.5 and da >= 0.5):
                    against.append(ch["label"])
                elif da <= -0.5 and db <= -0.5:
                    along.append(ch["label"])
            if against:
                out.append({"claims": [a, b], "against": against, "together": along})
    return out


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
    for c, moves in tab["targets"].items():
        d0 = _claim_distance(ref, c)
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
    lines += [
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
    return "\n".join(lines) + "\n"
