"""Figures of a sweep's results table (``results.nc``): responses and Sobol' indices."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_response", "plot_sobol"]


def _tick(v: Any) -> str:
    return f"{v:g}" if isinstance(v, (int, float, np.number)) else str(v)


def plot_response(
    ds: Any,
    params: Sequence[str],
    metric: str,
    *,
    design: str,
    log_params: Sequence[str] = (),
    title: str = "",
    steady: np.ndarray | None = None,
    labels: dict[str, str] | None = None,
) -> Figure:
    """One metric against the varied keys, successful runs only: for a 2-D grid a heat map and
    one line per value of the second key; otherwise one scatter (or line) panel per key.

    ``steady`` (bool, (n_run,)): runs that swam steadily; the others (transient metrics) are drawn
    as hollow markers (and ringed on a heat map). Default: every run steady. ``labels``: the axis
    label (with its unit) of a key or of ``metric.<name>``; default the key itself. A key in
    ``log_params`` gets a log axis (on a heat map its cells are the grid's values, in order)."""
    ok = ds.status.values == "ok"
    steady = np.ones(ok.size, dtype=bool) if steady is None else np.asarray(steady, dtype=bool)
    y = ds[f"metric.{metric}"].values
    lab = {**{p: p for p in params}, f"metric.{metric}": metric, **(labels or {})}
    if design == "grid" and len(params) == 2:
        fig = _grid_2d(ds, params[0], params[1], metric, ok, y, steady, lab, log_params)
    else:
        fig = Figure(figsize=(3.2 * len(params), 3))
        axes = fig.subplots(1, len(params), squeeze=False)
        for ax, p in zip(axes[0], params, strict=True):
            x = ds[p].values
            line = ax.plot(x[ok], y[ok], "-" if design == "grid" else "none", lw=1)[0]
            _markers(ax, x, y, ok, steady, line.get_color(), ms=3)
            ax.set_xlabel(lab[p], fontsize=8)
            ax.set_ylabel(lab[f"metric.{metric}"], fontsize=8)
            if p in log_params:
                _log_axis(ax, sorted(set(x[ok])) if design == "grid" else None)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def _log_axis(ax: Any, values: Sequence[Any] | None = None) -> None:
    """A log x axis; with the grid's ``values``, ticked at them in plain numbers (500, 1000)."""
    ax.set_xscale("log")
    if values is not None:
        ax.set_xticks(list(values), [_tick(v) for v in values])
        ax.xaxis.set_minor_formatter("")


def _markers(
    ax: Any, x: np.ndarray, y: np.ndarray, ok: np.ndarray, steady: np.ndarray, color: Any, ms: float
) -> None:
    """Filled markers for the steady runs, hollow ones for the unsteady (transient) runs."""
    for sel, face, label in ((ok & steady, color, None), (ok & ~steady, "none", "not steady")):
        if sel.any():
            ax.plot(x[sel], y[sel], "o", ms=ms, mfc=face, mec=color, ls="none", label=label)
    if (ok & ~steady).any():
        ax.legend(fontsize=6)


def _grid_2d(
    ds: Any,
    a: str,
    b: str,
    metric: str,
    ok: np.ndarray,
    y: np.ndarray,
    steady: np.ndarray,
    lab: dict[str, str],
    log_params: Sequence[str],
) -> Figure:
    va = sorted(set(ds[a].values[ok]))
    vb = sorted(set(ds[b].values[ok]))
    grid = np.full((len(vb), len(va)), np.nan)  # (n_b, n_a): rows are values of b
    for xa, xb, v in zip(ds[a].values[ok], ds[b].values[ok], y[ok], strict=True):
        grid[vb.index(xb), va.index(xa)] = v
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    im = ax1.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
    ax1.set_xticks(range(len(va)), [_tick(v) for v in va])
    ax1.set_yticks(range(len(vb)), [_tick(v) for v in vb])
    ax1.set_xlabel(lab[a])
    ax1.set_ylabel(lab[b])
    fig.colorbar(im, ax=ax1, label=lab[f"metric.{metric}"])
    bad = ok & ~steady
    if bad.any():  # unsteady cells ringed
        ax1.plot(
            [va.index(v) for v in ds[a].values[bad]],
            [vb.index(v) for v in ds[b].values[bad]],
            "o",
            ms=10,
            mfc="none",
            mec="white",
            ls="none",
            label="not steady",
        )
        ax1.legend(fontsize=6)
    xa_all, xb_all = ds[a].values, ds[b].values
    for j, xb in enumerate(vb):
        color = ax2.plot(va, grid[j], "-", lw=1, label=f"{lab[b]} = {_tick(xb)}")[0].get_color()
        row = ok & (xb_all == xb)
        for sel, face in ((row & steady, color), (row & ~steady, "none")):
            if sel.any():
                ax2.plot(xa_all[sel], y[sel], "o", ms=3, mfc=face, mec=color, ls="none")
    ax2.set_xlabel(lab[a])
    ax2.set_ylabel(lab[f"metric.{metric}"])
    if a in log_params:
        _log_axis(ax2, va)
    ax2.legend(fontsize=7)
    return fig


def plot_sobol(names: Sequence[str], indices: dict[str, dict[str, np.ndarray]]) -> Figure:
    """Bars of S1 and ST (95 % confidence) per parameter, one panel per metric.

    ``indices``: {metric: {"S1", "S1_conf", "ST", "ST_conf": arrays (n_params,)}}."""
    fig = Figure(figsize=(4 * len(indices), 3.5))
    axes = fig.subplots(1, len(indices), squeeze=False)
    xs = np.arange(len(names))
    for ax, (m, idx) in zip(axes[0], indices.items(), strict=True):
        ax.bar(xs - 0.2, idx["S1"], 0.4, yerr=idx["S1_conf"], label="S1", capsize=2)
        ax.bar(xs + 0.2, idx["ST"], 0.4, yerr=idx["ST_conf"], label="ST", capsize=2)
        ax.set_xticks(xs, [n.split(".")[-1] for n in names], rotation=30, fontsize=7)
        ax.set_title(m, fontsize=9)
        ax.set_ylabel("Sobol' index (dimensionless)", fontsize=8)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
