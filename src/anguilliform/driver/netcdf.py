"""A run's NetCDF file (h5netcdf): written atomically, read back with its configuration, and the
estimate of its size."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import xarray as xr

from .._io import atomic_path
from ..config import Config, _build


def write_dataset(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` to NetCDF (h5netcdf), atomically: a crash leaves no half file."""
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    return Path(path)


def read_dataset(path: str | Path) -> tuple[xr.Dataset, Config]:
    """The dataset of a result file written by :func:`write_dataset` and its configuration."""
    ds = xr.load_dataset(path, engine="h5netcdf")
    if "config" not in ds.attrs:
        raise ValueError(f"{path}: not an anguilliform result (no 'config' attribute)")
    cfg = _build(tomllib.loads(ds.attrs["config"]), source=str(ds.attrs.get("name", "custom")))
    return ds, cfg


def output_size(config: Config) -> int:
    """Estimated size (bytes) of the result of ``config``: 8 bytes per stored value, with
    ``simulation.t_end / simulation.output_interval`` samples (an upper bound under stop='steady')."""
    sim = config.simulation
    n, nj = sim.n_links, sim.n_links - 1
    per_sample = 6 * n + 3 * nj + 8  # (time, link), (time, joint) and (time,) variables
    if config.muscle_driven:
        per_sample += 7 * 2 * nj + (nj if config.drive.kind == "cpg" else 0)
    n_samples = math.floor(sim.t_end / sim.output_interval) + 2
    return 8 * per_sample * n_samples
