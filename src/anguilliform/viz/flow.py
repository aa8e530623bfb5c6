"""The wake of a run in Navier-Stokes water: the vorticity snapshots of its dataset with the body's
outline (docs/fluid.md, "Navier-Stokes water"); ``anguilliform plot RESULT.nc --vorticity`` and
the background of ``anguilliform animate`` for such a run.

    python -m anguilliform.viz.flow RESULT.nc OUT.png
"""

from __future__ import annotations

import sys
from typing import Any, NamedTuple

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

__all__ = ["Wake", "body_length", "body_outline", "nearest", "plot_wake", "wake_of"]

NO_VORTICITY = "the dataset has no vorticity: not a fluid.model = 'navier_stokes' run"


class Wake(NamedTuple):
    """A run's vorticity snapshots, in the lab frame."""

    t: np.ndarray  # (n_s,) snapshot times (s)
    x: np.ndarray  # (n_s, n_x) cell-centre x of each snapshot (m), the window's offset added
    y: np.ndarray  # (n_y,) cell-centre y (m)
    w: np.ndarray  # (n_s, n_x, n_y) vorticity (1/s)
    lim: float  # colour range: the 99.5th percentile of |w| over the second half of the run


def wake_of(ds: xr.Dataset) -> Wake:
    """The vorticity snapshots of ``ds`` (ValueError when it has none)."""
    if "vorticity" not in ds or ds.sizes.get("flow_time", 0) == 0:
        raise ValueError(NO_VORTICITY)
    w = np.asarray(ds.vorticity.values, dtype=float)
    x = ds.flow_x.values[None, :] + ds.flow_window_x0.values[:, None]
    late = w[w.shape[0] // 2 :]
    lim = float(np.percentile(np.abs(late), 99.5)) or 1.0
    return Wake(ds.flow_time.values, x, ds.flow_y.values, w, lim)


def nearest(times: np.ndarray, t: float) -> int:
    """The index of the time in ``times`` (s) nearest t (s); the first of two as near."""
    return int(np.argmin(np.abs(np.asarray(times, dtype=float) - t)))


def body_outline(ds: xr.Dataset, i: int, h: float) -> np.ndarray:
    """The body's outline at sample i: the centreline's nodes (head end, joints, tail end)
    offset by the half-width (the links' b, interpolated to the nodes, zero at the tail's tip)
    on either side, as one closed polygon (2 N + 3, 2) (m)."""
    x, y, phi = (np.asarray(ds[k].values[i], dtype=float) for k in ("x", "y", "phi"))
    b = np.asarray(ds["half_width"].values, dtype=float)
    c, s = np.cos(phi), np.sin(phi)
    nodes = np.concatenate(
        [np.stack([x - 0.5 * h * c, y - 0.5 * h * s], -1), [[x[-1] + 0.5 * h * c[-1],
                                                              y[-1] + 0.5 * h * s[-1]]]]
    )  # fmt: skip
    ang = np.concatenate([[phi[0]], 0.5 * (phi[:-1] + phi[1:]), [phi[-1]]])
    bn = np.concatenate([[b[0]], 0.5 * (b[:-1] + b[1:]), [0.0]])
    nrm = np.stack([-np.sin(ang), np.cos(ang)], -1) * bn[:, None]
    left, right = nodes + nrm, nodes - nrm
    return np.concatenate([left, right[::-1], left[:1]])


def draw_wake(ax: Any, wake: Wake, k: int, **kw: Any) -> Any:
    """Draw snapshot k of ``wake`` on ``ax`` (an image in the lab frame); returns the image."""
    x, y = wake.x[k], wake.y
    dx, dy = x[1] - x[0], y[1] - y[0]
    extent = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2)
    return ax.imshow(wake.w[k].T, origin="lower", extent=extent, cmap="RdBu_r",
                     vmin=-wake.lim, vmax=wake.lim, interpolation="bilinear", **kw)  # fmt: skip


def plot_wake(ds: xr.Dataset, n_panels: int = 3, length: float | None = None) -> Figure:
    """Vorticity (1/s) at ``n_panels`` snapshot times spread over the second two thirds of the
    run, the body's outline at the nearest sample drawn over it (m); ``length`` (m) is the body
    length (default: from the links' arc lengths, :func:`body_length`)."""
    wake = wake_of(ds)
    nt = wake.t.size
    picks = np.unique(np.linspace(nt // 3, nt - 1, n_panels).astype(int))
    h = (length or body_length(ds)) / ds.sizes["link"]
    fig = Figure(figsize=(8, 2.6 * len(picks)))
    axes = fig.subplots(len(picks), 1, squeeze=False)[:, 0]
    for ax, k in zip(axes, picks, strict=True):
        im = draw_wake(ax, wake, int(k))
        i = nearest(ds.time.values, wake.t[k])
        poly = body_outline(ds, i, h)
        ax.fill(poly[:, 0], poly[:, 1], color="0.75", ec="k", lw=0.8)
        ax.set_aspect("equal")
        ax.set_title(f"t = {wake.t[k]:.2f} s (body at {float(ds.time[i]):.2f} s)", fontsize=9)
        ax.set_ylabel("y (m)")
        fig.colorbar(im, ax=ax, label="vorticity (1/s)", shrink=0.8)
    axes[-1].set_xlabel("x (m)")
    fig.tight_layout()
    return fig


def body_length(ds: xr.Dataset) -> float:
    """The body length (m) of the run of ``ds``: N links of length h, whose midpoints lie at the
    arc lengths s_link = (i + 1/2) h, so that N h = s_link[0] + s_link[N - 1] (any posture)."""
    s = np.asarray(ds["s_link"].values, dtype=float)
    return float(s[0] + s[-1])


def main(argv: list[str] | None = None) -> None:
    """``python -m anguilliform.viz.flow RESULT.nc OUT.png``; a missing file or a run without
    flow snapshots is refused in one line (exit 2)."""
    from pathlib import Path

    from .._io import ArgumentParser
    from ..driver.result import open_result

    ap = ArgumentParser(description=__doc__.split("\n\n")[0].replace("\n", " "))
    ap.add_argument("result", type=Path, help="a navier_stokes run's result file (.nc)")
    ap.add_argument("png", type=Path, help="the figure to write (.png)")
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    if not a.result.is_file():
        ap.error(f"result file {str(a.result)!r} does not exist")
    res = open_result(a.result)
    if "vorticity" not in res.dataset:
        ap.error(f"{str(a.result)!r}: {NO_VORTICITY}")
    plot_wake(res.dataset, length=res.config.body.length).savefig(a.png, dpi=110)
    print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
