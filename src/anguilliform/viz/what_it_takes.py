"""The "what would it take" figure: claims × changes, coloured by the distance to the published
value (in tolerances, signed, diverging colormap), every cell labelled with the model's value."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib
import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

__all__ = ["CLIP", "plot_what_it_takes"]

#: Colour scale limit, in tolerances (a distance beyond it has the end colour).
CLIP = 6.0


def plot_what_it_takes(
    changes: Sequence[str],
    columns: Sequence[str],
    distance: np.ndarray,
    text: Sequence[Sequence[str]],
    within: np.ndarray,
    note: str = "",
) -> Figure:
    """Heat map of the claims (columns) under each change (rows).

    ``distance`` (n_changes, n_columns): (model − published) / tolerance under the default
    analysis; NaN for a qualitative criterion or a missing value (drawn grey). ``text``: the cell
    labels (the model's value, or holds / fails). ``within`` (n_changes, n_columns), bool: the
    cell meets the claim (|distance| ≤ 1, or the criterion holds), drawn with a black frame.
    ``note``: a line added below the legend (e.g. the changes that have no result).
    """
    n, m = distance.shape
    fig = Figure(figsize=(1.0 * m + 4.2, 0.42 * n + 2.4))
    ax = fig.subplots()
    norm = TwoSlopeNorm(vmin=-CLIP, vcenter=0.0, vmax=CLIP)
    masked = np.ma.masked_invalid(np.clip(distance, -CLIP, CLIP))
    cmap = matplotlib.colormaps["RdBu_r"].with_extremes(bad="0.88")
    im = ax.imshow(masked, cmap=cmap, norm=norm, aspect="auto")
    for i in range(n):
        for j in range(m):
            d = distance[i, j]
            dark = np.isfinite(d) and abs(d) > 0.6 * CLIP
            ax.text(
                j,
                i,
                text[i][j],
                ha="center",
                va="center",
                fontsize=7.5,
                color="white" if dark else "black",
                fontweight="bold" if within[i, j] else "normal",
            )
            if within[i, j]:
                ax.add_patch(
                    Rectangle((j - 0.46, i - 0.42), 0.92, 0.84, fill=False, lw=1.4, ec="black")
                )
    ax.set_xticks(range(m), columns, fontsize=8.5)
    ax.set_yticks(range(n), changes, fontsize=8.5)
    ax.xaxis.tick_top()
    ax.tick_params(axis="x", length=0, pad=4)
    ax.set_xticks(np.arange(-0.5, m), minor=True)
    ax.set_yticks(np.arange(-0.5, n), minor=True)
    ax.grid(which="minor", color="white", lw=1.5)
    ax.tick_params(which="minor", length=0)
    cb = fig.colorbar(im, ax=ax, fraction=0.03, pad=0.02)
    cb.set_label(
        f"(model − published) / tolerance\n(default analysis; clipped at ±{CLIP:g})", fontsize=8.5
    )
    fig.text(
        0.01,
        0.005,
        "Framed, bold: within the tolerance (or the criterion holds). Grey: a qualitative "
        "criterion. Blue: below the published value, red: above. Rows: each change "
        "recalibrated (its c_ζ)." + (f" {note}" if note else ""),
        fontsize=8,
        va="bottom",
    )
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig
