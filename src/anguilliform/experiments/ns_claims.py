"""The findings of Tytell, Hsu, Williams, Cohen & Fauci (2010, PNAS 107:19832) as claims with
verdicts, judged on the study's stiffness and frequency sweeps (docs/three_fluids.md), and the
plain answers to the source's questions from the study's numbers.

Each claim function takes the sweep's rows (dicts with the sweep variable and the metrics of
:mod:`.ns_study`) and returns ``{"claim", "verdict", "detail"}``; the verdict is "holds", "fails"
or "not testable" (with the reason in the detail). Thresholds are stated in :data:`THRESHOLDS`.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = [
    "THRESHOLDS",
    "best_stiffness_differs",
    "kinematics_depend_on_stiffness",
    "negative_work_with_frequency",
    "tytell_claims",
]

#: T1: the kinematics "differ" when a kinematic metric changes by more than this fraction over the
#: sweep; T3: negative work has "emerged" when |W-|/W+ at the highest frequency is at least
#: ``emerge_fraction`` and at least ``emerge_factor`` x its value at the lowest.
THRESHOLDS = {"kinematics_change": 0.10, "emerge_fraction": 0.10, "emerge_factor": 2.0}


def _finite(v: Any) -> bool:
    return isinstance(v, int | float) and math.isfinite(v)


def kinematics_depend_on_stiffness(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """T1: identical activation gives different kinematics at different body stiffness: the tail
    amplitude or the curvature-wave speed changes by more than 10 % over the sweep."""
    claim = "identical activation gives different kinematics at different body stiffness"
    changes = {}
    for key in ("tail_amplitude", "curvature_wave_speed"):
        vals = [r[key] for r in rows if _finite(r.get(key))]
        if len(vals) >= 2 and min(vals) > 0:
            changes[key] = max(vals) / min(vals) - 1.0
    if not changes:
        return {
            "claim": claim,
            "verdict": "not testable",
            "detail": "fewer than two runs with finite kinematics",
        }
    big = max(changes.values())
    detail = ", ".join(f"{k} varies by {100 * v:.0f} %" for k, v in changes.items())
    verdict = "holds" if big > THRESHOLDS["kinematics_change"] else "fails"
    return {"claim": claim, "verdict": verdict, "detail": f"{detail} over {len(rows)} stiffnesses"}


def _argmax(rows: list[dict[str, Any]], key: str) -> int | None:
    vals = [(r[key], i) for i, r in enumerate(rows) if _finite(r.get(key))]
    return max(vals)[1] if vals else None


def best_stiffness_differs(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """T2: the stiffness best for acceleration (from rest) differs from the stiffness best for
    steady speed. Needs steady speeds; both optima at the same end of the sweep is inconclusive
    (either may lie beyond it)."""
    claim = "the stiffness best for acceleration differs from the one best for steady speed"
    i_u, i_a = _argmax(rows, "swim_speed"), _argmax(rows, "acceleration_from_rest")
    if i_u is None or i_a is None or len(rows) < 3:
        return {
            "claim": claim,
            "verdict": "not testable",
            "detail": "fewer than three runs with speed and acceleration",
        }
    e_u, e_a = rows[i_u]["young_modulus"], rows[i_a]["young_modulus"]
    detail = f"fastest at E = {e_u:g} Pa, best acceleration at E = {e_a:g} Pa"
    if not all(r.get("steady") for r in rows):
        return {"claim": claim, "verdict": "not testable",
                "detail": detail + " (the last-cycle speed is not steady in every run)"}  # fmt: skip
    edges = {0, len(rows) - 1}
    if i_u == i_a and i_u in edges:
        return {"claim": claim, "verdict": "not testable",
                "detail": detail + " (both at the sweep's end: the optima may lie beyond it)"}  # fmt: skip
    return {"claim": claim, "verdict": "holds" if i_u != i_a else "fails", "detail": detail}


def negative_work_with_frequency(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """T3: negative muscle work emerges at higher tail-beat frequency (open loop): |W-|/W+ at the
    highest frequency is >= 10 % and >= 2 x its value at the lowest (the tail beats at the
    activation frequency: the body is driven without feedback)."""
    claim = "negative muscle work emerges at higher tail-beat frequency"
    pts = [(r["frequency"], -r["work_negative"] / r["work_positive"]) for r in rows
           if _finite(r.get("work_negative")) and _finite(r.get("work_positive"))
           and r["work_positive"] > 0]  # fmt: skip
    if len(pts) < 2:
        return {
            "claim": claim,
            "verdict": "not testable",
            "detail": "fewer than two runs with muscle work",
        }
    pts.sort()
    q_lo, q_hi = pts[0][1], pts[-1][1]
    detail = "|W-|/W+ " + ", ".join(f"{q:.2f} at {f:g} Hz" for f, q in pts)
    ok = q_hi >= THRESHOLDS["emerge_fraction"] and q_hi >= THRESHOLDS["emerge_factor"] * q_lo
    return {"claim": claim, "verdict": "holds" if ok else "fails", "detail": detail}


def tytell_claims(study: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """{fluid: [T1, T2, T3]} from the study's sweeps."""
    out = {}
    for fluid in study.get("stiffness", {}):
        stiff = [r for r in study["stiffness"][fluid] if "error" not in r]
        freq = [r for r in study.get("frequency", {}).get(fluid, []) if "error" not in r]
        out[fluid] = [
            kinematics_depend_on_stiffness(stiff),
            best_stiffness_differs(stiff),
            negative_work_with_frequency(freq),
        ]
    return out
