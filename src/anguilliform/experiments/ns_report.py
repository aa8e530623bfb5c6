"""The three-fluid study's report (docs/three_fluids.md): its tables (Markdown), the verdicts of
Tytell et al.'s claims, the plain answers to the source's questions and the files
(``three_fluids.json``, ``three_fluids.md``, ``figures/three_fluids_*.png``), all from the study's
rows (:mod:`.ns_study`)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from .._io import write_text_atomic
from .ns_claims import tytell_claims

__all__ = [
    "answers",
    "caveat",
    "claims_table",
    "distance_table",
    "energy_table",
    "kinematics_table",
    "markdown",
    "sweep_tables",
    "write_study",
]

LABEL = {"resistive": "resistive", "combined": "combined", "navier_stokes": "**Navier–Stokes**"}
LAMPREY = {"wave_speed_ratio": 0.72, "phase_lag_24": 0.10, "phase_lag_76": 0.23}


def _f(v: Any, scale: float = 1.0, fmt: str = ".3f") -> str:
    if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v):
        return "–"
    return format(scale * v, fmt)


def _rows(study: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    return [(n, f, r) for n, by in study["experiments"].items() for f, r in by.items()]


def _table(head: list[str], lines: list[list[str]]) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(out + ["| " + " | ".join(c) + " |" for c in lines])


def kinematics_table(study: dict[str, Any]) -> str:
    head = ["preset", "fluid", "ratio", "speed BL/s", "slip", "head amp", "tail amp",
            "lag 24 %", "lag 76 %", "steady"]  # fmt: skip
    keys = ("wave_speed_ratio", "swim_speed", "slip", "head_amplitude", "tail_amplitude",
            "phase_lag_24", "phase_lag_76")  # fmt: skip
    lines = []
    for n, f, r in _rows(study):
        cells = [_f(r.get(k)) for k in keys]
        if "error" in r:
            cells = ["failed: " + r["error"][:60]] + [""] * (len(keys) - 1)
        lines.append([n, LABEL[f], *cells, _steady(r)])
    lines.append(["lamprey", "", "0.72 ± 0.07", "", "", "", "", "0.10", "0.23", ""])
    return _table(head, lines)


def energy_table(study: dict[str, Any]) -> str:
    head = ["preset", "fluid", "W+ mJ", "W− mJ", "W+ rear mJ", "W− rear mJ", "thrust mN",
            "P water mW", "η Froude", "COT J/(kg m)", "a₀ BL/s²"]  # fmt: skip
    lines = []
    for n, f, r in _rows(study):
        lines.append([n, LABEL[f], _f(r.get("work_positive"), 1e3), _f(r.get("work_negative"), 1e3),
                      _f(r.get("work_positive_rear"), 1e3), _f(r.get("work_negative_rear"), 1e3),
                      _f(r.get("thrust"), 1e3), _f(r.get("power_to_water"), 1e3),
                      _f(r.get("froude_efficiency")), _f(r.get("cost_of_transport")),
                      _f(r.get("acceleration_from_rest"), fmt=".4f")])  # fmt: skip
    return _table(head, lines)


def _ratio(a: Any, b: Any) -> float | None:
    ok = all(isinstance(v, int | float) and math.isfinite(v) for v in (a, b))
    return a / b if ok and b != 0 else None


def distance_table(study: dict[str, Any]) -> str:
    """Cheap fluid / Navier-Stokes, experiment by experiment."""
    head = ["preset", "speed res/NS", "speed comb/NS", "tail amp res/NS", "tail amp comb/NS",
            "W+ res/NS", "W+ comb/NS"]  # fmt: skip
    lines = []
    for n, by in study["experiments"].items():
        ns = by.get("navier_stokes")
        if ns is None or "error" in ns:
            continue
        cells = []
        for key in ("swim_speed", "tail_amplitude", "work_positive"):
            for cheap in ("resistive", "combined"):
                r = by.get(cheap, {})
                cells.append(_f(_ratio(r.get(key), ns.get(key)), fmt=".2f"))
        lines.append([n, *cells])
    return _table(head, lines) if lines else "(no Navier–Stokes runs)"


def _steady(r: dict[str, Any]) -> str:
    if "error" in r:
        return "failed: " + r["error"].split(":")[0]
    return "yes" if r.get("steady") else "no"


def sweep_tables(study: dict[str, Any]) -> str:
    st = [[LABEL[f], _f(r["young_modulus"], fmt="g"), _f(r.get("swim_speed")),
           _f(r.get("acceleration_from_rest"), fmt=".4f"), _f(r.get("tail_amplitude")),
           _f(r.get("curvature_wave_speed")), _steady(r)]
          for f, rows in study.get("stiffness", {}).items() for r in rows]  # fmt: skip
    fq = [[LABEL[f], _f(r["frequency"], fmt="g"), _f(r.get("work_positive"), 1e3),
           _f(r.get("work_negative"), 1e3), _f(_ratio(-(r.get("work_negative") or 0.0),
           r.get("work_positive")), fmt=".2f"), _f(r.get("swim_speed"))]
          for f, rows in study.get("frequency", {}).items() for r in rows]  # fmt: skip
    return (
        _table(["fluid", "E Pa", "speed BL/s", "a₀ BL/s²", "tail amp", "c_curv BL/s", "steady"], st)
        + "\n\n"
        + _table(["fluid", "f Hz", "W+ mJ", "W− mJ", "|W−|/W+", "speed BL/s"], fq)
    )


def claims_table(study: dict[str, Any]) -> str:
    lines = [[LABEL[f], c["claim"], f"**{c['verdict']}**", c["detail"]]
             for f, cs in tytell_claims(study).items() for c in cs]  # fmt: skip
    return _table(["fluid", "Tytell et al. 2010", "verdict", "numbers"], lines)


def caveat(study: dict[str, Any]) -> str:
    s = study["settings"]
    text = (
        f"Every run from rest to t = {s['t_end']:g} s; every fluid at density {s['density']:g} "
        f"kg/m³ and viscosity {s['viscosity']:g} Pa s ({s['viscosity'] / 1e-3:g} × water's)."
    )
    if "navier_stokes" not in s["fluids"]:
        return text
    return text + (
        f" Navier–Stokes: lbmpy D2Q9, {s['cells']} cells per body length, box "
        f"{s['box_length']:g} × {s['box_width']:g} l, lattice viscosity {s['lattice_viscosity']:g}. "
        "**The Navier–Stokes column is not grid-converged, its swimmer is known to be slow and its "
        'thrust is not validated** (docs/fluid.md, "Navier-Stokes water"): its numbers are '
        "what this coarse 2-D slice gives, not the real water's."
    )


def answers(study: dict[str, Any]) -> list[tuple[str, str]]:
    """The source's questions with the study's plain answers, from its numbers."""
    from .ns_answers import (
        answer_cheap_vs_ns,
        answer_efficiency,
        answer_negative_work,
        answer_stiffening,
    )

    return [
        ("Is negative work at the tail important for thrust?", answer_negative_work(study)),
        ("Does tail stiffening matter?", answer_stiffening(study)),
        ("What is the efficiency?", answer_efficiency(study)),
        ("How far are the cheap fluids from the Navier–Stokes water?", answer_cheap_vs_ns(study)),
    ]


def markdown(study: dict[str, Any]) -> str:
    parts = [
        "## The study: control and the experiments in three fluids",
        caveat(study),
        "### Kinematics (ratio = curvature / activation wave speed; amplitudes in BL; lags in cycles)",
        kinematics_table(study),
        "### Muscle work (last cycle, both sides; rear = last third), thrust, power, efficiency",
        energy_table(study),
        "### How far the cheap fluids are from the Navier–Stokes water (ratio cheap / NS)",
        distance_table(study),
    ]
    if study.get("stiffness") or study.get("frequency"):
        parts += ["### Sweeps on control (Tytell et al. 2010's variables)", sweep_tables(study),
                  "### Tytell et al. (2010) as claims", claims_table(study)]  # fmt: skip
    parts.append("### Plain answers")
    parts += [f"**{q}** {a}" for q, a in answers(study)]
    cpu = study.get("cpu_s", 0.0)
    parts.append(
        f"CPU time of all runs: {cpu:.0f} s (the machine shared; `cpu_s` per row in the JSON)."
    )
    return "\n\n".join(parts) + "\n"


def write_study(study: dict[str, Any], out: Path, figures: bool = True) -> list[Path]:
    """Write ``three_fluids.json``, ``three_fluids.md`` and (``figures``) the three PNGs under
    ``out``; returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "three_fluids.json", out / "three_fluids.md"]
    write_text_atomic(paths[0], json.dumps(study, indent=1) + "\n")
    write_text_atomic(paths[1], markdown(study))
    if figures:
        from ..viz._save import save_png
        from ..viz.ns_study import plot_control, plot_overview, plot_sweeps

        fig_dir = out / "figures"
        fig_dir.mkdir(exist_ok=True)
        paths.append(save_png(plot_overview(study), fig_dir / "three_fluids_overview.png", dpi=100))
        if "control" in study["experiments"]:
            paths.append(
                save_png(plot_control(study), fig_dir / "three_fluids_control.png", dpi=100)
            )
        if study.get("stiffness") or study.get("frequency"):
            paths.append(save_png(plot_sweeps(study), fig_dir / "three_fluids_sweeps.png", dpi=100))
    return paths
