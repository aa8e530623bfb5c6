"""The results of a sweep as a labelled dataset (:func:`open_sweep`): one dimension per grid
parameter (a flat ``point`` dimension for the other designs), CF ``units`` and ``long_name`` on
every variable, global attributes, no dots in the names.

The file ``results.nc`` keeps its flat layout (dimension ``run``, one row per finished run,
variables ``section.key`` and ``metric.<name>``: what the report and older readers expect) and
gains the same attributes (:func:`table_attrs`). The mapping (docs/sweeps.md):

- a varied key ``body.young_modulus`` -> the dimension (grid) or coordinate ``body_young_modulus``;
- ``metric.swim_speed`` -> ``swim_speed``;
- ``status`` (``ok``, ``failed``, or ``not run`` for a point the journal does not hold yet),
  ``error``, ``wall_time_s`` as they are; ``index`` -> ``design_index``; the coordinate ``run``
  (the point's key) -> the variable ``point_key``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ...analysis.metric_info import cf_metric_attrs, cf_unit
from ...analysis.metrics import METRIC_UNITS
from ...config import ConfigError, load_config
from ...config.symbols import parameter_rows
from ...driver import cf_global_attributes
from .spec import SweepSpec

__all__ = ["open_sweep", "read_sweep", "table_attrs", "variable_name"]

#: Status of a point of the design that the journal does not hold (not run yet, or interrupted).
NOT_RUN = "not run"
_FIXED = {
    "status": {"long_name": "outcome of the run: ok, failed or not run"},
    "error": {"long_name": "error message of a failed run"},
    "wall_time_s": {"units": "s", "long_name": "wall-clock time of the run"},
    "index": {"long_name": "index of the point in the design"},
    "run": {"long_name": "the point's identity: hash of its configuration and version"},
}


def variable_name(key: str) -> str:
    """The dataset name of a column of ``results.nc``: ``metric.swim_speed`` -> ``swim_speed``,
    ``body.young_modulus`` -> ``body_young_modulus``, ``index`` -> ``design_index``."""
    if key.startswith("metric."):
        return key.removeprefix("metric.")
    return {"index": "design_index", "run": "point_key"}.get(key, key.replace(".", "_"))


def _parameter_attrs(key: str, values: np.ndarray) -> dict[str, Any]:
    rows = {r.key: r for r in parameter_rows()}
    row = rows.get(key)
    attrs: dict[str, Any] = {"config_key": key}
    if row is None:  # a design coordinate interpreted by a custom runner
        attrs["long_name"] = key
        return attrs
    # the unit is the units attribute's, not the long name's: "Young's modulus E (Pa)" -> "... E"
    name = row.description.replace(f" ({row.unit})", "") if row.unit else row.description
    attrs["long_name"] = name.strip() or key
    if values.dtype.kind in "fiu":
        attrs["units"] = cf_unit(row.unit)
    return attrs


def table_attrs(key: str, values: np.ndarray) -> dict[str, Any]:
    """The CF attributes of a column of ``results.nc`` (its name as written there)."""
    if key in _FIXED:
        return dict(_FIXED[key])
    if key.startswith("metric."):
        name = key.removeprefix("metric.")
        return cf_metric_attrs(name, METRIC_UNITS.get(name, "1"))
    return _parameter_attrs(key, values)


def read_sweep(out: Path) -> tuple[SweepSpec, Any]:
    """The specification (``spec.json``) and the flat table (``results.nc``) of a sweep
    directory; ConfigError naming the directory when either cannot be read."""
    import xarray as xr

    try:
        spec_d = json.loads((out / "spec.json").read_text())
        spec = SweepSpec(**{k: v for k, v in spec_d.items() if k in SweepSpec.__dataclass_fields__})
        ds = xr.load_dataset(out / "results.nc", engine="h5netcdf")
    except (OSError, ValueError, TypeError) as exc:
        raise ConfigError(f"{out}: not a readable sweep directory ({exc})") from None
    return spec, ds


def open_sweep(out: str | Path) -> Any:
    """The sweep in directory ``out`` as an ``xarray.Dataset`` (module docstring): a grid has one
    dimension per varied key, in the specification's order, with its values as coordinates;
    every other design a dimension ``point`` (the design's order) with the varied keys as
    coordinates along it. Points of the design not in the table (an interrupted sweep) have
    status ``not run`` and NaN metrics."""
    out = Path(out)
    spec, flat = read_sweep(out)
    return gridded(spec, flat, source=str(out))


def _base_values(spec: SweepSpec) -> dict[str, Any]:
    """The base configuration's value of every key (with ``[fixed]``): what a point leaves out."""
    try:
        data = load_config(spec.base, spec.fixed).to_dict()
    except ConfigError:  # the base file changed or is gone: the missing values stay NaN
        return {}
    return {
        f"{s}.{k}": v for s, sec in data.items() if isinstance(sec, dict) for k, v in sec.items()
    }


def _column(values: list[Any]) -> np.ndarray:
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.asarray(values, dtype=float)
    return np.asarray([str(v) for v in values], dtype=object)


def gridded(spec: SweepSpec, flat: Any, source: str = "") -> Any:
    """The labelled dataset of :func:`open_sweep` from a specification and its flat table."""
    import xarray as xr

    n_design = len(spec.points()) if spec.design != "grid" else None
    by_index = {int(i): k for k, i in enumerate(flat["index"].values)}
    columns = [str(v) for v in flat.data_vars if str(v) not in ("index",)]
    varied = list(spec.parameters) or sorted({k for p in spec.points_list for k in p})
    if spec.design == "grid":
        axes = {k: list(spec.parameters[k]["values"]) for k in varied}
        shape = tuple(len(v) for v in axes.values())
        dims = tuple(variable_name(k) for k in varied)
        positions = list(np.ndindex(*shape))  # the design's order: the last key fastest
    else:
        shape, dims = (n_design or 0,), ("point",)
        positions = [(i,) for i in range(shape[0])]
    data: dict[str, Any] = {}
    for col in [c for c in columns if c not in varied] + ["index", "run"]:
        src = flat[col].values if col != "run" else flat["run"].values
        numeric = src.dtype.kind in "fiub"
        arr = np.full(shape, np.nan if numeric else "", dtype=float if numeric else object)
        for i, pos in enumerate(positions):
            row = by_index.get(i)
            if row is not None:
                arr[pos] = src[row] if numeric else str(src[row])
            elif col == "status":
                arr[pos] = NOT_RUN
            elif col == "index":
                arr[pos] = i
        name = variable_name(col)
        data[name] = (dims, arr, table_attrs(col, arr))
    coords: dict[str, Any] = {}
    if spec.design == "grid":
        for k, dim in zip(varied, dims, strict=True):
            vals = _column(axes[k])
            coords[dim] = (dim, vals, _parameter_attrs(k, vals))
    else:
        base = _base_values(spec)
        points = spec.points()
        for k in varied:
            vals = _column([p.get(k, base.get(k, np.nan)) for p in points])
            coords[variable_name(k)] = ("point", vals, _parameter_attrs(k, vals))
        coords["point"] = ("point", np.arange(shape[0]), {"long_name": "point of the design"})
    ds = xr.Dataset(data, coords=coords)
    ds["design_index"] = ds["design_index"].astype(int)
    ds["design_index"].attrs.update(_FIXED["index"])
    title = f"anguilliform sweep {spec.name!r}: {spec.description or spec.design}"
    ds.attrs.update(cf_global_attributes(title, f"sweep.open {source}".strip()))
    keep = ("anguilliform_version", "config_hash", "lock_hash", "points_sha256")
    ds.attrs.update({k: flat.attrs[k] for k in keep if k in flat.attrs})
    ds.attrs.update(
        {
            "sweep_name": spec.name,
            "sweep_description": spec.description,
            "sweep_base": spec.base,
            "sweep_design": spec.design,
            "sweep_seed": spec.seed,
            "sweep_fixed": json.dumps(spec.fixed, default=str),
            "sweep_parameters": json.dumps(spec.parameters, default=str),
        }
    )
    return ds
