"""The comparison figure of a measured midline and a model run (docs/kinematics.md)."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..analysis.passage import unwrap_times

__all__ = ["plot_kinematics_comparison"]


def plot_kinematics_comparison(animal: dict[str, Any], model: dict[str, Any]) -> Figure:
    """Passage times of the curvature maxima (left) and the lateral amplitude envelope (right)
    along the body, of the animal and the model (:func:`~..analysis.kinematics.analyse_midline`
    results; positions in BL, times in cycles from the cycle start, amplitudes in BL)."""
    fig = Figure(figsize=(9.0, 3.6), layout="constrained")
    ax_t, ax_a = fig.subplots(1, 2)
    for res, label, style in ((animal, "animal", "o"), (model, "model", "-")):
        period = 1.0 / res["frequency"]
        for key, tone in (("t_convex", "C0"), ("t_concave", "C1")):
            tt = unwrap_times(res[key], period)
            tt = (tt - res["cycle_start_s"]) / period
            tt -= np.floor(tt[0])
            ax_t.plot(res["s_wave"], tt, style, color=tone, ms=3, label=f"{label} {key[2:]}")
        ax_a.plot(
            res["s"],
            res["amplitude"],
            style,
            color="k" if label == "model" else "C3",
            ms=3,
            label=label,
        )
    ax_t.set(xlabel="arc length s (BL)", ylabel="passage time (cycles)", title="curvature extrema")
    ax_a.set(xlabel="arc length s (BL)", ylabel="lateral amplitude (BL)", title="envelope")
    ax_t.legend(fontsize=7)
    ax_a.legend(fontsize=7)
    return fig
