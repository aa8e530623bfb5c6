"""The outcome of a run: :class:`Result` (its dataset, configuration, status, message, solver
statistics and metrics), made when a run ends (:func:`make_result`) or read from its file
(:func:`open_result`)."""

from __future__ import annotations

import copy
import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..analysis.metrics import METRIC_UNITS, RunAnalysis, compute_metrics, per_joint_arrays
from ..config import Config
from ..model.swimmer import Swimmer
from .dataset import build_dataset
from .netcdf import read_dataset, write_dataset

#: Accessors of :class:`Result` that the layers above provide (``plot``: the figures, from
#: :mod:`anguilliform.viz.accessor`), registered with :func:`register_result_accessor`.
_ACCESSORS: dict[str, Callable[[Result], Any]] = {}


def register_result_accessor(name: str) -> Callable[[type], type]:
    """Class decorator: ``Result.<name>`` returns an instance of the class made from the result
    (xarray's accessor pattern; the figures live above the driver)."""

    def register(cls: type) -> type:
        _ACCESSORS[name] = cls
        return cls

    return register


@dataclass
class Result:
    """The outcome of :func:`~anguilliform.simulate`: an xarray Dataset plus solver
    statistics.

    ``dataset`` has dims ``time``, ``link``, ``joint`` (and ``side`` for muscles); its attributes hold
    the configuration as TOML (``config``), the package version and the solver statistics.
    """

    dataset: xr.Dataset
    config: Config
    # the metrics computed when the run ended (kept only if computing them raised no warning)
    _metrics: dict[str, Any] | None = field(default=None, repr=False, compare=False)

    @property
    def status(self) -> int:
        """0 finished, -1 failed (non-finite or solver), -2 ``simulation.max_steps`` exceeded,
        -3 interrupted (SIGINT/SIGTERM); the last three only on partial results."""
        return int(self.dataset.attrs["status"])

    @property
    def message(self) -> str:
        return str(self.dataset.attrs["message"])

    @property
    def nfev(self) -> int:
        return int(self.dataset.attrs["nfev"])

    @property
    def wall_time(self) -> float:
        return float(self.dataset.attrs["wall_time_s"])

    def metrics(self) -> dict[str, Any]:
        """Scalar metrics of the run (see :func:`anguilliform.analysis.metrics.compute_metrics`).

        Those of a finished run were computed once when it ended and are returned again (a
        copy); a result read from a file, or one whose metrics warned (the warnings are the
        caller's to see), computes them here.
        """
        if self._metrics is None:
            return compute_metrics(self.dataset, self.config)
        return copy.deepcopy(self._metrics)

    @property
    def plot(self) -> Any:
        """The figures of the run, the same as ``anguilliform plot`` draws, each returning a
        matplotlib Figure: ``result.plot.waves()``, ``.snapshots()``, ``.muscles()``,
        ``.phase()``, ``.path()`` (:class:`anguilliform.viz.accessor.ResultPlot`)."""
        if "plot" not in _ACCESSORS:  # registered by the public API (``from anguilliform import``)
            raise AttributeError(
                "Result.plot: the figures are registered by the public API; use "
                "anguilliform.simulate / anguilliform.open_result (or import anguilliform.viz.accessor)"
            )
        return _ACCESSORS["plot"](self)

    def to_netcdf(self, path: str | Path) -> Path:
        """Write the dataset to NetCDF (h5netcdf), atomically: a crash leaves no half file."""
        return write_dataset(self.dataset, path)


def open_result(path: str | Path) -> Result:
    """Read a result file written by :meth:`Result.to_netcdf`."""
    return Result(*read_dataset(path))


def make_result(
    sw: Swimmer, config: Config, T: np.ndarray, Y: np.ndarray, attrs: dict[str, Any],
    complete: bool, per_joint: bool = True,
) -> Result:  # fmt: skip
    """The result of a run: samples T (n_t,) s and Y (n_state, n_t), solver statistics ``attrs``.

    A ``complete`` run (not failed, not interrupted) also gets the per-joint analysis (muscle
    drive; unless ``per_joint`` is false: for a caller that keeps only the metrics, which do
    not read it) and its metrics as attributes; both share one
    :class:`~anguilliform.analysis.metrics.RunAnalysis`, so the waves are analysed and the muscle
    work integrated once.
    """
    ds = build_dataset(sw, T, Y, attrs)
    analysis = RunAnalysis(ds, config)
    if complete and sw.muscle_driven and per_joint:
        ds = per_joint_arrays(ds, config, analysis=analysis)
    result = Result(ds, config)
    if complete:
        _store_metrics(result, analysis)
    return result


def _store_metrics(result: Result, analysis: RunAnalysis) -> None:
    """The run's scalar metrics as attributes ``metric_<name>`` (None omitted, bools as 0/1), kept
    in the result for :meth:`Result.metrics`."""
    try:  # a convenience for the file: warnings (e.g. no wave to fit) are the caller's to see
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            metrics = compute_metrics(result.dataset, result.config, analysis=analysis)
    except (ValueError, TypeError, np.linalg.LinAlgError):  # e.g. less than one cycle recorded
        return
    if not caught:
        result._metrics = copy.deepcopy(metrics)
    attrs = result.dataset.attrs
    for k, v in metrics.items():
        if v is None:
            continue
        if isinstance(v, dict):  # e.g. wave_speed_ratio_variants: NetCDF attributes are flat
            attrs[f"metric_{k}"] = json.dumps(v)
        else:
            attrs[f"metric_{k}"] = int(v) if isinstance(v, bool) else v
    units = {k: METRIC_UNITS.get(k, "") for k in metrics if metrics[k] is not None}
    attrs["metric_units"] = json.dumps(units)
