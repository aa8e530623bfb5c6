"""Plain answers to the source's questions ("A more realistic model of vortex generation will also
be needed to determine if negative work and tail stiffening are important in thrust generation,
and to enable more definitive studies of swimming efficiency"), each a paragraph computed from the
three-fluid study's rows (:mod:`.ns_study`); docs/three_fluids.md."""

from __future__ import annotations

import math
import statistics
from typing import Any

__all__ = ["answer_cheap_vs_ns", "answer_efficiency", "answer_negative_work", "answer_stiffening"]

NAME = {"resistive": "resistive", "combined": "combined", "navier_stokes": "Navier–Stokes"}
NS_LIMIT = (
    "The Navier–Stokes column cannot settle it at this resolution: it is not grid-converged and "
    "its thrust is not validated."
)


def _ok(*vs: Any) -> bool:
    return all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in vs
    )


def _spearman(x: list[float], y: list[float]) -> float | None:
    if len(x) < 4:
        return None
    from scipy.stats import spearmanr

    rho = float(spearmanr(x, y).statistic)
    return rho if math.isfinite(rho) else None


def _fluids(study: dict[str, Any]) -> list[str]:
    return list(study["settings"]["fluids"])


def _limit(study: dict[str, Any]) -> str:
    return NS_LIMIT if "navier_stokes" in _fluids(study) else ""


def answer_negative_work(study: dict[str, Any]) -> str:
    """The rear third's share of the negative work in control, and across the muscle-driven
    experiments the rank correlation of the rear's negative work with the thrust."""
    exps = study["experiments"]
    parts = []
    for fluid in _fluids(study):
        c = exps.get("control", {}).get(fluid, {})
        text = f"{NAME[fluid]}:"
        if _ok(c.get("work_negative_rear"), c.get("work_negative"), c.get("work_positive")):
            share = c["work_negative_rear"] / c["work_negative"] if c["work_negative"] else 0.0
            text += (f" in control the rear third does {100 * share:.0f} % of the negative work "
                     f"({1e3 * c['work_negative_rear']:.3f} of {1e3 * c['work_negative']:.3f} mJ; "
                     f"|W−|/W+ = {-c['work_negative'] / c['work_positive']:.2f} over the body)")  # fmt: skip
        pts = [(-r["work_negative_rear"], r["thrust"]) for n, by in exps.items()
               if n != "no_fluid" and (r := by.get(fluid)) and _ok(r.get("work_negative_rear"), r.get("thrust"))]  # fmt: skip
        rho = _spearman([p[0] for p in pts], [p[1] for p in pts])
        if rho is not None:
            text += f"; across {len(pts)} experiments the rank correlation of the rear's |W−| with the thrust is {rho:+.2f}"
        if text.endswith(":"):
            text += " no run"
        parts.append(text + ".")
    return (
        " ".join(parts) + " These are correlations over experiments that change several things at "
        "once, not a test of cause (that needs the negative work removed at the same kinematics, "
        "which this study does not do), so the answer is: not established here. " + _limit(study)
    )


def answer_stiffening(study: dict[str, Any]) -> str:
    """The speed's range over the stiffness sweep, and stiff against control; the speed "depends"
    on the stiffness when it spans more than 10 % (ns_claims.THRESHOLDS)."""
    from .ns_claims import THRESHOLDS

    parts, spread = [], {}
    for fluid in _fluids(study):
        rows = [r for r in study.get("stiffness", {}).get(fluid, []) if _ok(r.get("swim_speed"))]
        text = f"{NAME[fluid]}:"
        if len(rows) >= 2:
            lo, hi = (
                min(rows, key=lambda r: r["swim_speed"]),
                max(rows, key=lambda r: r["swim_speed"]),
            )
            text += (f" over E = {rows[0]['young_modulus']:g}–{rows[-1]['young_modulus']:g} Pa the "
                     f"speed spans {lo['swim_speed']:.3f} (E = {lo['young_modulus']:g}) to "
                     f"{hi['swim_speed']:.3f} BL/s (E = {hi['young_modulus']:g})")  # fmt: skip
            if lo["swim_speed"] > 0:
                spread[NAME[fluid]] = hi["swim_speed"] / lo["swim_speed"] - 1.0
        by = study["experiments"]
        c, s = by.get("control", {}).get(fluid, {}), by.get("stiff", {}).get(fluid, {})
        if _ok(c.get("swim_speed"), s.get("swim_speed")) and c["swim_speed"] > 0:
            text += f"; `stiff` swims {s['swim_speed'] / c['swim_speed']:.2f} × control's speed"
        parts.append(text + ("." if not text.endswith(":") else " no run."))
    big = [k for k, v in spread.items() if v > THRESHOLDS["kinematics_change"]]
    small = [k for k, v in spread.items() if v <= THRESHOLDS["kinematics_change"]]
    verdict = (f" The body's stiffness changes the speed by more than 10 % in: {', '.join(big) or 'none'}"
               f"; by less in: {', '.join(small) or 'none'}.") if spread else ""  # fmt: skip
    return (
        " ".join(parts) + verdict + " The package's stiffness is the whole body's E (there is no "
        "tail-only stiffening, and the muscles' own stiffening is not separated), so whether "
        "stiffening the *tail* matters is not answered. " + _limit(study)
    )


def answer_efficiency(study: dict[str, Any]) -> str:
    c = study["experiments"].get("control", {})
    parts = []
    for fluid in _fluids(study):
        r = c.get(fluid, {})
        if _ok(r.get("froude_efficiency")) or _ok(r.get("cost_of_transport")):
            eta = f"{r['froude_efficiency']:.2f}" if _ok(r.get("froude_efficiency")) else "–"
            cot = f"{r['cost_of_transport']:.3f}" if _ok(r.get("cost_of_transport")) else "–"
            parts.append(f"{NAME[fluid]} η = {eta}, COT = {cot} J/(kg m)")
    mu = study["settings"]["viscosity"]
    return (
        "Control, last cycle: " + "; ".join(parts) + f". At μ = {mu:g} Pa s and from rest to "
        f"{study['settings']['t_end']:g} s, not the animal's steady swimming at Re ≈ 10⁴: the "
        "efficiency of the lamprey itself cannot be answered at this resolution. " + _limit(study)
    )


def answer_cheap_vs_ns(study: dict[str, Any]) -> str:
    exps = study["experiments"]
    parts = []
    for cheap in ("resistive", "combined"):
        for key, what in (("swim_speed", "speed"), ("tail_amplitude", "tail amplitude")):
            q = [by[cheap][key] / by["navier_stokes"][key] for n, by in exps.items()
                 if n != "no_fluid" and cheap in by and "navier_stokes" in by
                 and _ok(by[cheap].get(key), by["navier_stokes"].get(key))
                 and by["navier_stokes"][key] > 0]  # fmt: skip
            if q:
                parts.append(f"{cheap} {what} / NS: median {statistics.median(q):.2f} "
                             f"(range {min(q):.2f}–{max(q):.2f}, {len(q)} experiments)")  # fmt: skip
    if not parts:
        return "No Navier–Stokes runs in this study."
    return (
        "; ".join(parts)
        + ". Experiment by experiment in the table above. "
        + NS_LIMIT
        + " So the distance measured is to this coarse 2-D slice, not to the real water."
    )
