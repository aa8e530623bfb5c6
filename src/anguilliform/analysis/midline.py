"""Midlines in a format that video tracking also produces (docs/kinematics.md).

A midline is a body's centreline sampled at points ordered from the head, frame by frame. The
model's midline (:func:`model_midline`) has N + 1 points per frame: the head end, the N − 1 joints
and the tail end of the chain, at arc lengths 0, h, 2h, ..., l from the head (h = l / N).

Two file forms, chosen by the extension (:func:`write_midline`, :func:`read_midline`):

* ``.csv``: the long format, one row per (time, point), columns ``time`` (s), ``arclength``
  (from the head), ``x``, ``y``; rows of one frame ordered from head to tail. A tracked midline may
  be in any length unit (pixels) and may drop frames or points; ``arclength`` is then optional (it
  only orders the points of a frame; the analysis measures the arc length from x, y itself).
* ``.nc`` / ``.h5``: an xarray Dataset (NetCDF4 via h5netcdf), dims ``(time, point)``, variables
  ``x``, ``y`` (time, point), coordinate ``arclength`` (point), CF units attributes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from .._io import atomic_path, write_text_atomic
from ..config import Config

__all__ = [
    "MIDLINE_COLUMNS",
    "MidlineTable",
    "midline_table",
    "model_midline",
    "read_midline",
    "write_midline",
]

#: The columns of the long CSV format, in order, and their units (the model's midline: SI).
MIDLINE_COLUMNS = {"time": "s", "arclength": "m", "x": "m", "y": "m"}


@dataclass(frozen=True)
class MidlineTable:
    """A midline in long form: one entry per (time, point), each array (n_rows,).

    ``arclength`` orders the points of a frame (None: the rows' order). Lengths in any one unit.
    """

    time: np.ndarray  # s
    x: np.ndarray
    y: np.ndarray
    arclength: np.ndarray | None = None

    def frames(self, min_points: int = 4) -> tuple[np.ndarray, list[np.ndarray]]:
        """Frame times (n_frames,) in s, increasing, and each frame's points (n_points_k, 2) from
        the head. Rows with a non-finite coordinate are dropped, then frames with fewer than
        ``min_points`` points."""
        keep = np.isfinite(self.time) & np.isfinite(self.x) & np.isfinite(self.y)
        order_key = np.arange(self.time.size, dtype=float)
        if self.arclength is not None:
            keep &= np.isfinite(self.arclength)
            order_key = self.arclength
        idx = np.flatnonzero(keep)
        idx = idx[np.lexsort((order_key[idx], self.time[idx]))]
        t = self.time[idx]
        times, start = np.unique(t, return_index=True)
        bounds = [*start[1:], idx.size]
        out_t, out_p = [], []
        for tk, a, b in zip(times, start, bounds, strict=True):
            if b - a >= min_points:
                rows = idx[a:b]
                out_t.append(tk)
                out_p.append(np.stack([self.x[rows], self.y[rows]], -1))
        return np.array(out_t, dtype=float), out_p


def model_midline(ds: xr.Dataset, config: Config) -> xr.Dataset:
    """The chain's midline: head end, joints and tail end (dims ``time``, ``point``: N + 1 points).

    Joint j (between links j and j + 1) is at r_j + (h/2) t_j, the head end at r_1 − (h/2) t_1, the
    tail end at r_N + (h/2) t_N (r link midpoints, t = (cos φ, sin φ) link tangents; spec S 1–4).
    Arc lengths from the head: k h, k = 0..N (m).
    """
    phi = ds["phi"].values  # (n_t, N)
    xm, ym = ds["x"].values, ds["y"].values
    n = phi.shape[1]
    h = config.body.length / n
    cx, cy = 0.5 * h * np.cos(phi), 0.5 * h * np.sin(phi)
    x = np.concatenate([xm[:, :1] - cx[:, :1], xm + cx], axis=1)  # head, joints, tail
    y = np.concatenate([ym[:, :1] - cy[:, :1], ym + cy], axis=1)
    s = np.arange(n + 1) * h
    coords = {
        "time": ("time", ds["time"].values, {"units": "s", "standard_name": "time", "axis": "T"}),
        "point": ("point", np.arange(n + 1), {"units": "1", "long_name": "point index (0: head)"}),
        "arclength": ("point", s, {"units": "m", "long_name": "arc length from the head"}),
    }
    data = {
        "x": (("time", "point"), x, {"units": "m", "long_name": "midline x"}),
        "y": (("time", "point"), y, {"units": "m", "long_name": "midline y"}),
    }
    attrs = {
        "Conventions": "CF-1.10",
        "title": f"midline of anguilliform run {config.name!r}",
        "points": "head end, the N-1 joints, tail end of the chain",
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _to_csv(mid: xr.Dataset) -> str:
    t = mid["time"].values
    s = mid["arclength"].values
    n_t, n_p = mid["x"].shape
    table = np.column_stack(
        [
            np.repeat(t, n_p),
            np.tile(s, n_t),
            mid["x"].values.ravel(),
            mid["y"].values.ravel(),
        ]
    )
    lines = [",".join(MIDLINE_COLUMNS)]
    lines += [",".join(f"{v:.17g}" for v in row) for row in table]  # exact round trip
    return "\n".join(lines) + "\n"


def write_midline(mid: xr.Dataset, path: str | Path) -> Path:
    """Write a midline (:func:`model_midline`) as ``.csv`` (long format) or ``.nc``/``.h5``
    (NetCDF4), atomically; raises ValueError for another extension."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return write_text_atomic(path, _to_csv(mid))
    if suffix in (".nc", ".h5"):
        with atomic_path(path) as tmp:
            mid.to_netcdf(tmp, engine="h5netcdf")
        return path
    raise ValueError(f"{str(path)!r}: a midline is written as .csv, .nc or .h5")


def _read_csv(path: Path) -> MidlineTable:
    with path.open() as f:
        header = [c.strip().lower() for c in f.readline().split(",")]
    missing = [c for c in ("time", "x", "y") if c not in header]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)} (header: {header})")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {data.shape[1]} values per row, {len(header)} columns named")
    col = {c: data[:, i] for i, c in enumerate(header)}
    return MidlineTable(col["time"], col["x"], col["y"], col.get("arclength"))


def read_midline(path: str | Path) -> MidlineTable:
    """Read a midline file (module docstring); raises ValueError on a malformed one."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        return _read_csv(path)
    ds = xr.load_dataset(path, engine="h5netcdf")
    for name in ("x", "y"):
        if name not in ds or ds[name].dims != ("time", "point"):
            raise ValueError(f"{path}: no variable {name!r} with dims (time, point)")
    return midline_table(ds)


def midline_table(mid: xr.Dataset) -> MidlineTable:
    """A midline Dataset (dims time, point; :func:`model_midline`) in long form."""
    n_t, n_p = mid["x"].shape
    s = mid["arclength"].values if "arclength" in mid.coords else np.arange(n_p, dtype=float)
    return MidlineTable(
        np.repeat(mid["time"].values.astype(float), n_p),
        mid["x"].values.ravel(),
        mid["y"].values.ravel(),
        np.tile(s, n_t),
    )
