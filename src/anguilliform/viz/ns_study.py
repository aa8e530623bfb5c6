"""The three-fluid study's figures (docs/three_fluids.md), drawn from the study's JSON rows
(:mod:`anguilliform.experiments.ns_study`): no run is repeated."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .plotting import LAMPREY_PHASE_LAG

__all__ = ["plot_control", "plot_overview", "plot_sweeps"]

STYLES = {
    "resistive": ("C0", "o", "resistive"),
    "combined": ("C3", "^", "combined"),
    "navier_stokes": ("C2", "s", "Navier–Stokes"),
}


def _val(row: dict[str, Any], key: str) -> float:
    v = row.get(key)
    return float(v) if isinstance(v, int | float) and v is not None else np.nan


def plot_overview(study: dict[str, Any]) -> Figure:
    """Wave-speed ratio, speed, tail amplitude and Froude efficiency of every experiment, one
    marker per fluid."""
    exps = study["experiments"]
    names = list(exps)
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    panels = (("wave_speed_ratio", "wave-speed ratio"), ("swim_speed", "speed (BL/s)"),
              ("tail_amplitude", "tail amplitude (BL)"), ("froude_efficiency", "Froude efficiency"))  # fmt: skip
    x = np.arange(len(names))
    for ax, (key, label) in zip(axes, panels, strict=True):
        for k, (fluid, (col, mk, lab)) in enumerate(STYLES.items()):
            y = [_val(exps[n].get(fluid, {}), key) for n in names]
            ax.plot(x + 0.15 * (k - 1), y, mk, color=col, ms=5, ls="none", label=lab)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].axhline(0.72, color="k", lw=0.8, ls=":", label="lamprey 0.72")
    axes[0].legend(fontsize=8)
    for ax in axes[2:]:
        ax.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
    fig.suptitle(_grid_title(study), fontsize=9)
    return fig


def _grid_title(study: dict[str, Any]) -> str:
    s = study["settings"]
    ns = (f"; Navier–Stokes {s['cells']} cells per length (not grid-converged)"
          if "navier_stokes" in s["fluids"] else "")  # fmt: skip
    return f"from rest to {s['t_end']:g} s; every fluid at μ = {s['viscosity']:g} Pa s{ns}"


def plot_control(study: dict[str, Any]) -> Figure:
    """Control: phase lag along the body against the lamprey's, and positive and negative muscle
    work per joint (both sides), one line per fluid."""
    rows = study["experiments"].get("control", {})
    fig = Figure(figsize=(10, 4), layout="constrained")
    a1, a2 = fig.subplots(1, 2)
    for fluid, (col, mk, lab) in STYLES.items():
        r = rows.get(fluid)
        if not r or "s_joint" not in r:
            continue
        s = np.array(r["s_joint"])
        lag = np.array([np.nan if v is None else v for v in r["phase_lag"]])
        a1.plot(s, lag, "-", marker=mk, ms=3, color=col, label=lab)
        a2.plot(s, 1e3 * np.array(r["work_positive_per_joint"]), "-", color=col, label=f"{lab} W+")
        a2.plot(s, 1e3 * np.array(r["work_negative_per_joint"]), "--", color=col, label=f"{lab} W−")
    lx, ly = zip(*LAMPREY_PHASE_LAG, strict=True)
    a1.plot(lx, ly, "ks", ms=7, label="lamprey")
    a1.set(xlabel="position s/l", ylabel="phase lag (cycle)", title="control: phase lag")
    a2.axhline(0, color="k", lw=0.6)
    a2.set(xlabel="position s/l", ylabel="work per joint, last cycle (mJ)",
           title="control: positive (—) and negative (--) muscle work")  # fmt: skip
    a1.legend(fontsize=8)
    a2.legend(fontsize=7, ncol=2)
    fig.suptitle(_grid_title(study), fontsize=9)
    return fig


def plot_sweeps(study: dict[str, Any]) -> Figure:
    """Tytell et al.'s variables: speed and acceleration from rest against Young's modulus, and the
    negative-to-positive work ratio against the activation frequency."""
    fig = Figure(figsize=(12, 3.8), layout="constrained")
    a1, a2, a3 = fig.subplots(1, 3)
    for fluid, (col, mk, lab) in STYLES.items():
        st = [r for r in study.get("stiffness", {}).get(fluid, []) if "error" not in r]
        if st:
            e = [r["young_modulus"] for r in st]
            a1.plot(e, [_val(r, "swim_speed") for r in st], "-", marker=mk, color=col, label=lab)
            a2.plot(e, [_val(r, "acceleration_from_rest") for r in st], "-", marker=mk, color=col,
                    label=lab)  # fmt: skip
        fq = [r for r in study.get("frequency", {}).get(fluid, []) if "error" not in r]
        if fq:
            q = [-_val(r, "work_negative") / _val(r, "work_positive") for r in fq]
            a3.plot([r["frequency"] for r in fq], q, "-", marker=mk, color=col, label=lab)
    for ax in (a1, a2):
        ax.set_xscale("log")
        ax.set_xlabel("Young's modulus E (Pa)")
    a1.set(ylabel="speed, last cycle (BL/s)", title="speed vs stiffness")
    a2.set(ylabel="acceleration from rest (BL/s²)", title="acceleration vs stiffness")
    a3.set(
        xlabel="activation frequency (Hz)", ylabel="|W−| / W+", title="negative work vs frequency"
    )
    for ax in (a1, a2, a3):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(_grid_title(study), fontsize=9)
    return fig
