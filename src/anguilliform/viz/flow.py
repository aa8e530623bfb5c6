"""The wake of a run in Navier-Stokes water: the vorticity snapshots of its dataset with the body's
outline (docs/fluid.md, "Navier-Stokes water").

    python -m anguilliform.viz.flow RESULT.nc OUT.png
"""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.figure import Figure

__all__ = ["plot_wake"]


def plot_wake(ds: xr.Dataset, n_panels: int = 3) -> Figure:
    """Vorticity (1/s) at ``n_panels`` snapshot times spread over the run, the body's link
    midpoints at the nearest sample drawn over it, in the window's frame (m)."""
    if "vorticity" not in ds:
        raise ValueError("the dataset has no vorticity: not a fluid.model = 'navier_stokes' run")
    nt = ds.sizes["flow_time"]
    picks = np.unique(np.linspace(max(nt // 3, 0), nt - 1, n_panels).astype(int))
    fig, axes = plt.subplots(len(picks), 1, figsize=(8, 2.6 * len(picks)), squeeze=False)
    w_all = ds.vorticity.values
    lim = float(np.percentile(np.abs(w_all[picks]), 99.5)) or 1.0
    for ax, k in zip(axes[:, 0], picks, strict=True):
        t = float(ds.flow_time[k])
        x = ds.flow_x.values + float(ds.flow_window_x0[k])
        im = ax.pcolormesh(x, ds.flow_y.values, w_all[k].T, cmap="RdBu_r", vmin=-lim, vmax=lim,
                           shading="auto")  # fmt: skip
        i = int(np.argmin(np.abs(ds.time.values - t)))
        ax.plot(ds.x.values[i], ds.y.values[i], "k-", lw=2.5)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.2f} s", fontsize=9)
        ax.set_ylabel("y (m)")
        fig.colorbar(im, ax=ax, label="vorticity (1/s)", shrink=0.8)
    axes[-1, 0].set_xlabel("x (m)")
    fig.tight_layout()
    return fig


def main() -> None:
    ds = xr.open_dataset(sys.argv[1])
    plot_wake(ds).savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
