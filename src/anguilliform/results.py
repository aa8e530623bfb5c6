"""The outcome of a run: :class:`Result`, its status codes and errors, its labelled CF-1.10 dataset
(``build_dataset``) and its NetCDF file (written atomically, read by :func:`open_result`).

Variables of the dataset and their units: docs/metrics.md. Shapes: links ``(N,)``, joints
``(N-1,)``, muscles ``(2, N-1)`` (side, joint), time series ``(n_times, ...)``.
"""

from __future__ import annotations

import copy
import datetime as _dt
import json
import math
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline

from ._io import atomic_path
from ._version import __version__, provenance
from .analysis.metrics import METRIC_UNITS, RunAnalysis, compute_metrics, per_joint_arrays
from .config import Config, _build
from .model.chain import midpoint_kinematics
from .model.rhs import sample_states, term_variables
from .model.state import FINAL_STATE
from .model.swimmer import Swimmer

__all__ = [
    "FAILED",
    "FINISHED",
    "INTERRUPTED",
    "STEP_CAP",
    "Result",
    "SimulationError",
    "SimulationInterrupted",
    "build_dataset",
    "cf_global_attributes",
    "open_result",
    "output_size",
]

# Result.status (dataset attribute ``status``)
FINISHED, FAILED, STEP_CAP, INTERRUPTED = 0, -1, -2, -3


class SimulationError(RuntimeError):
    """The integration failed or a quantity became non-finite.

    Attributes
    ----------
    time : float
        Simulated time (s) at which the failure was detected.
    quantity : str
        The state entry (or its derivative) that went non-finite, or the solver's message.
    partial : Result | None
        The result up to the last good output sample.
    """

    def __init__(self, message: str, time: float, quantity: str, partial: Result | None):
        super().__init__(message)
        self.time = time
        self.quantity = quantity
        self.partial = partial


class SimulationInterrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM arrived during :func:`~anguilliform.simulate.simulate`; the run
    stopped cleanly.

    A subclass of :class:`KeyboardInterrupt`, not of :class:`SimulationError`, so that an
    interrupt keeps its usual meaning in library code: ``except SimulationError`` (or
    ``except Exception``) around a run does not swallow it, ``except KeyboardInterrupt`` catches it.

    Attributes
    ----------
    time : float
        Simulated time (s) reached.
    signum : int
        The signal (``signal.SIGINT`` or ``signal.SIGTERM``).
    partial : Result
        The result up to ``time`` (also written to ``output`` when one was given).
    """

    def __init__(self, message: str, time: float, signum: int, partial: Result | None):
        super().__init__(message)
        self.time = time
        self.signum = signum
        self.partial = partial


@dataclass
class Result:
    """The outcome of :func:`~anguilliform.simulate.simulate`: an xarray Dataset plus solver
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

    def to_netcdf(self, path: str | Path) -> Path:
        """Write the dataset to NetCDF (h5netcdf), atomically: a crash leaves no half file."""
        with atomic_path(path) as tmp:
            self.dataset.to_netcdf(tmp, engine="h5netcdf")
        return Path(path)


def open_result(path: str | Path) -> Result:
    """Read a result file written by :meth:`Result.to_netcdf`."""
    ds = xr.load_dataset(path, engine="h5netcdf")
    if "config" not in ds.attrs:
        raise ValueError(f"{path}: not an anguilliform result (no 'config' attribute)")
    cfg = _build(tomllib.loads(ds.attrs["config"]), source=str(ds.attrs.get("name", "custom")))
    return Result(ds, cfg)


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


def make_result(
    sw: Swimmer, config: Config, T: np.ndarray, Y: np.ndarray, attrs: dict[str, Any], complete: bool
) -> Result:
    """The result of a run: samples T (n_t,) s and Y (n_state, n_t), solver statistics ``attrs``.

    A ``complete`` run (not failed, not interrupted) also gets the per-joint analysis (muscle
    drive) and its metrics as attributes; both share one
    :class:`~anguilliform.analysis.metrics.RunAnalysis`, so the waves are analysed and the muscle
    work integrated once.
    """
    ds = build_dataset(sw, T, Y, attrs)
    analysis = RunAnalysis(ds, config)
    if complete and sw.muscle_driven:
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


def cf_global_attributes(title: str, what: str) -> dict[str, str]:
    """The CF-1.10 global attributes of every file the package writes (docs/metrics.md)."""
    now = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    return {
        "Conventions": "CF-1.10",
        "title": title,
        "history": f"{now} anguilliform {__version__}: {what}",
        "source": f"anguilliform {__version__}, neuromechanical swimming model",
        "references": "McMillen, Williams & Holmes (2008), PLoS Comput Biol 4(8): e1000157",
    }


def build_dataset(sw: Swimmer, T: np.ndarray, Y: np.ndarray, attrs: dict[str, Any]) -> xr.Dataset:
    """Labelled arrays of a run: T (n_t,) output times (s), Y (n_state, n_t) states (SI units)."""
    data = _body_variables(sw, T, Y)
    ds = xr.Dataset(data, coords=_coordinates(sw, T))
    title = f"anguilliform run {sw.config.name!r}: {sw.config.description or 'custom'}"
    ds.attrs.update(
        {
            **cf_global_attributes(title, "simulate"),
            "config": sw.config.to_toml(),
            "name": sw.config.name,
            # the package version, config_hash and lock_hash (a NetCDF attribute cannot be null)
            **{k: v for k, v in provenance(sw.config).items() if v is not None},
            "spec": "McMillen, Williams & Holmes (2008), PLoS Comput Biol 4(8): e1000157",
            **attrs,
        }
    )
    return ds


def _var(dims: tuple[str, ...], values: Any, units: str, long_name: str) -> tuple:
    return (dims, values, {"units": units, "long_name": long_name})


def _body_variables(sw: Swimmer, T: np.ndarray, Y: np.ndarray) -> dict[str, Any]:
    """Positions, velocities, angles, curvature and energies of the links (time, link|joint), and
    the variables of every force term (``Term.variables``: elastic energy, muscles, CPG, ...)."""
    h = sw.h
    st = sw.unpack(Y)
    phi, om = st["phi"].T, st["omega"].T  # (n_t, N)
    # midpoints r_{i+1} = r_i + (h/2)(t_i + t_{i+1}) and their time derivatives (spec S 1-4)
    x, y, vx, vy = midpoint_kinematics(st["x1"], st["y1"], st["vx1"], st["vy1"], phi, om, h, axis=1)
    samples = sample_states(sw, T, Y, vx, vy)
    m = sw.mass
    psi = np.diff(phi, axis=1)
    # curvature by cubic spline of the link angles (spec §9)
    curv = CubicSpline(sw.s_link, phi, axis=1)(sw.s_joint, 1) if sw.n >= 4 else psi / h
    kinetic = 0.5 * ((m * (vx**2 + vy**2)).sum(1) + (sw.inertia * om**2).sum(1))
    ang_mom = (m * (x * vy - y * vx)).sum(1) + (sw.inertia * om).sum(1)  # about the origin
    tl, tj, t_ = ("time", "link"), ("time", "joint"), ("time",)
    final = "full state vector at the last sample, SI units per entry (restart; anguilliform.model.state)"
    return {
        "x": _var(tl, x, "m", "link midpoint x"),
        "y": _var(tl, y, "m", "link midpoint y"),
        "phi": _var(tl, phi, "rad", "link angle"),
        "vx": _var(tl, vx, "m/s", "link midpoint x velocity"),
        "vy": _var(tl, vy, "m/s", "link midpoint y velocity"),
        "omega": _var(tl, om, "rad/s", "link angular velocity"),
        "joint_angle": _var(tj, psi, "rad", "joint angle phi[j+1] - phi[j]"),
        "curvature": _var(tj, curv, "1/m", "spline dphi/ds"),
        "preferred_curvature": _var(
            tj, samples.kappa, "1/m", "preferred curvature kappa (spec §8, §9)"
        ),
        "com_x": _var(t_, (m * x).sum(1) / m.sum(), "m", "centre of mass x"),
        "com_y": _var(t_, (m * y).sum(1) / m.sum(), "m", "centre of mass y"),
        "kinetic_energy": _var(t_, kinetic, "J", "kinetic energy"),
        "momentum_x": _var(t_, (m * vx).sum(1), "kg m/s", "linear momentum x"),
        "momentum_y": _var(t_, (m * vy).sum(1), "kg m/s", "linear momentum y"),
        "angular_momentum": _var(t_, ang_mom, "kg m^2/s", "angular momentum about the origin"),
        "half_width": _var(("link",), sw.b_link, "m", "half-width b at link midpoint"),
        "bending_stiffness": _var(("joint",), sw.EI, "N m^2", "bending stiffness EI at joint"),
        **term_variables(sw, samples),
        FINAL_STATE: _var(("state",), Y[:, -1], "1", final),
    }


def _coordinates(sw: Swimmer, T: np.ndarray) -> dict[str, Any]:
    n = sw.n
    time_attrs = {"units": "s", "long_name": "simulated time", "standard_name": "time", "axis": "T"}
    coords: dict[str, Any] = {
        "time": ("time", T, time_attrs),
        "link": _var(("link",), np.arange(1, n + 1), "1", "link index (1: head)"),
        "joint": _var(("joint",), np.arange(1, n), "1", "joint index (j joins links j and j+1)"),
        "s_link": _var(("link",), sw.s_link, "m", "arc length of link midpoint"),
        "s_joint": _var(("joint",), sw.s_joint, "m", "arc length of joint"),
        "state": ("state", sw.layout.labels(), {"long_name": "state vector entry"}),
    }
    if sw.muscle_driven:
        coords["side"] = ("side", ["left", "right"], {"long_name": "body side of the muscle"})
    return coords
