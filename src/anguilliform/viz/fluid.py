"""The water-inertia study's figure (docs/fluid.md)."""

from __future__ import annotations

from matplotlib.figure import Figure

from ..analysis.waves import wave_analysis
from ..driver import Result
from .plotting import LAMPREY_PHASE_LAG

__all__ = ["plot_water_phase_lag"]

_STYLES = {
    "resistive": ("C0", "o", "resistive (Taylor)"),
    "combined": ("C3", "^", "combined (Taylor + Lighthill added mass)"),
}


def plot_water_phase_lag(runs: dict[str, Result]) -> Figure:
    """Phase lag (cycle) against position s/l of the control under each fluid model in ``runs``
    ({"resistive" | "combined": result}), with the lamprey's values."""
    fig = Figure(figsize=(6.5, 4.6))
    ax = fig.subplots()
    for model, res in runs.items():
        col, mk, lab = _STYLES[model]
        w = wave_analysis(res.dataset, res.config)
        ax.plot(
            w["s"] / res.config.body.length,
            w["phase_lag"],
            "-",
            marker=mk,
            ms=4,
            color=col,
            label=f"control, {lab}",
        )
    lx, ly = zip(*LAMPREY_PHASE_LAG, strict=True)
    ax.plot(lx, ly, "ks", ms=8, label="lamprey (0.10 → 0.23)")
    ax.set_xlabel("position s/l")
    ax.set_ylabel("phase lag, activation onset → max convex curvature (cycle)")
    ax.set_title(
        "Phase lag along the body: does water inertia move it towards the lamprey's?", fontsize=9
    )
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig
