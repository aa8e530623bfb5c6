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
fails. A claim is reached by a change when its strict verdict under it is ``reproduced``. The
runner and the report are :mod:`.what_it_takes_report`.
"""

from __future__ import annotations

import math
from typing import Any

from .claims import PREDICTIONS
from .readings import CATEGORICAL, CONTINUOUS, DISCRETE, list_readings, load_reading
from .verdicts import strict_verdict

__all__ = [
    "ONE_PARAMETER",
    "SHIPPED",
    "SHORT",
    "change_points",
    "claim_distance",
    "takes_table",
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
        d0, d1 = claim_distance(ref, c), claim_distance(cells, c)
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


def claim_distance(cells: dict[str, dict[str, Any]], claim: str) -> float:
    """The largest |distance| (in tolerances) of ``claim``'s finite cells; NaN if it has none."""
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
            da0, db0 = claim_distance(ref, a), claim_distance(ref, b)
            if not (math.isfinite(da0) and math.isfinite(db0)):
                continue
            against, along = [], []
            for ch in changes[1:]:
                if "cells" not in ch:
                    continue
                da = claim_distance(ch["cells"], a) - da0
                db = claim_distance(ch["cells"], b) - db0
                if (da <= -0.5 and db >= 0.5) or (db <= -0.5 and da >= 0.5):
                    against.append(ch["label"])
                elif da <= -0.5 and db <= -0.5:
                    along.append(ch["label"])
            if against:
                out.append({"claims": [a, b], "against": against, "together": along})
    return out
