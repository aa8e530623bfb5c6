"""Parameter sweeps from Python: build a specification, run it, open its results as a labelled
``xarray.Dataset`` (docs/sweeps.md has the specification's keys and the dataset's layout)::

    import anguilliform as ag

    spec = ag.sweep.spec({
        "base": "control",
        "fixed": {"simulation.t_end": 4.0, "simulation.stop": "t_end"},
        "parameters": {
            "body.young_modulus": {"values": [500.0, 1000.0, 2000.0]},
            "body.damping": {"values": [25.0, 50.0]},
        },
    })
    ds = ag.sweep.run(spec, "sd")           # dims (body_young_modulus, body_damping)
    ds.wave_speed_ratio.plot()              # units and long names on every variable
    ds = ag.sweep.open("sd")                # the same, from the directory

The dataset: a grid has one dimension per varied key (``body.young_modulus`` ->
``body_young_modulus``, its values as the coordinate, the specification's order); the other
designs one dimension ``point`` with the varied keys as coordinates along it. Variables: every
metric (``swim_speed``, ``wave_speed_ratio``, ..., ``steady`` a 0/1 flag), ``status`` (``ok``,
``failed``, ``not run``), ``error``, ``wall_time_s``, ``design_index``, ``point_key``; each with
``long_name`` and (numbers) UDUNITS ``units``; the sweep's specification and provenance as global
attributes. The directory's ``results.nc`` keeps its flat layout (dimension ``run``, names
``metric.<name>``), which the command line reads.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import xarray as xr

    from .experiments.sweep import SweepSpec

__all__ = ["load", "open", "report", "run", "spec"]


def spec(data: Mapping[str, Any], name: str = "sweep") -> SweepSpec:
    """A sweep specification from its tables as a mapping: the keys of a specification file
    (``base``, ``design``, ``fixed``, ``parameters``, ``points``, ``seed``, ``samples``,
    ``description``; docs/sweeps.md), validated as a file is, every point's configuration too.

    Raises
    ------
    anguilliform.ConfigError
        Naming the key, its value and what is allowed, before any run.
    """
    from .experiments.sweep import sweep_spec

    return sweep_spec(dict(data), name)


def load(path: str | Path) -> SweepSpec:
    """A specification from a TOML file, or a shipped one by name (``"stiffness_damping"``,
    ``"sobol_ratio"``); ConfigError naming the file, key, value and what is allowed."""
    from .experiments.sweep import load_sweep

    return load_sweep(path)


def run(
    spec: SweepSpec | Mapping[str, Any] | str | Path,
    out: str | Path | None = None,
    *,
    jobs: int | None = None,
    scheduler: Any = None,
    keep_runs: bool = False,
    progress: bool = False,
    overwrite: bool = False,
) -> xr.Dataset:
    """Run a sweep (every point not yet in ``out``'s journal) and return :func:`open` of it.

    Parameters
    ----------
    spec
        A :func:`spec`, a mapping for it, or a file or shipped name for :func:`load`.
    out
        The sweep directory (resumed when it holds the same specification; refused, naming what
        differs, when another, unless ``overwrite``). None: a temporary directory, removed once
        the dataset is read (nothing kept on disk).
    jobs
        Local worker processes (default: one per CPU); ignored with ``scheduler``.
    scheduler
        A ``dask.distributed`` Client or a scheduler address ``tcp://host:port``.
    keep_runs, progress, overwrite
        Keep every run's NetCDF file in ``out/runs``; show a progress bar; discard an earlier
        sweep of another specification in ``out``.

    A failed point is a row with status ``failed`` and its error, not an exception; Ctrl-C
    stops the workers and keeps every finished run (rerun to resume).
    """
    from .experiments.sweep import run_sweep

    resolved = _as_spec(spec)
    directory = Path(tempfile.mkdtemp(prefix="anguilliform-sweep-")) if out is None else Path(out)
    try:
        run_sweep(
            resolved,
            directory,
            jobs=jobs,
            scheduler=scheduler,
            keep_runs=keep_runs,
            progress=progress,
            overwrite=overwrite,
        )
        return open(directory)
    finally:
        if out is None:
            shutil.rmtree(directory, ignore_errors=True)


def _as_spec(given: SweepSpec | Mapping[str, Any] | str | Path) -> SweepSpec:
    from .experiments.sweep import SweepSpec

    if isinstance(given, SweepSpec):
        return given
    return load(given) if isinstance(given, (str, Path)) else spec(given)


def open(directory: str | Path) -> xr.Dataset:
    """The sweep in ``directory`` as a labelled, in-memory dataset (module docstring); any sweep
    directory, written by this version or an earlier one. ConfigError when it is not one."""
    from .experiments.sweep import open_sweep

    return open_sweep(directory)


def report(directory: str | Path, metrics: list[str] | None = None) -> Path:
    """Write ``directory/report.md`` and its figures (``anguilliform sweep-report``); returns the
    report's path."""
    from .experiments.sweep import sweep_report

    return sweep_report(Path(directory), metrics)
