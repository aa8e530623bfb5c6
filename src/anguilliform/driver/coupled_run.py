"""The front door of a run in Navier-Stokes water: :func:`simulate_navier_stokes` steps a
:class:`~.coupled.CoupledRun` to ``simulation.t_end`` and makes the run's
:class:`~.result.Result`: the body's samples as every run's, plus the per-link hydrodynamic forces
and torques, the power delivered to the water and decimated vorticity snapshots (CF attributes).
Interruptible (SIGINT/SIGTERM between flow steps) like every run.
"""

from __future__ import annotations

import signal
from pathlib import Path

import numpy as np
import xarray as xr

from ..config import Config
from ..model.flow import Lattice, require_engine
from ..numerics.kernel_cache import drop_stale_kernels
from .coupled import CoupledRun, clock
from .errors import SimulationError, SimulationInterrupted
from .result import Result, make_result
from .signals import Signals

__all__ = ["refuse_restart_options", "simulate_navier_stokes"]


def refuse_restart_options(reference: bool, has_initial: bool, t_start: float) -> None:
    """Refuse what a run in Navier-Stokes water cannot do: the numpy reference, a restart from a
    result (the flow state is not stored), a start time other than 0 s."""
    if reference or has_initial or t_start != 0.0:
        raise ValueError(
            f"fluid.model = 'navier_stokes' with reference = {reference}, initial = "
            f"{'a result' if has_initial else None}, t_start = {t_start} s: it runs "
            "from rest or initial_state only (reference False, no initial, t_start 0)"
        )


def simulate_navier_stokes(
    config: Config,
    *,
    output: str | Path | None = None,
    initial_state: np.ndarray | None = None,
    handle_signals: bool = True,
    t_end: float | None = None,
) -> Result:
    """Integrate the swimmer of ``config`` (fluid.model = 'navier_stokes') from rest (or
    ``initial_state``) to ``t_end`` (s; default ``simulation.t_end``); raises as
    :func:`~.simulation.simulate`."""
    t_stop = config.simulation.t_end if t_end is None else float(t_end)
    if not (np.isfinite(t_stop) and t_stop > 0.0):
        raise ValueError(f"t_end = {t_end}: must be a finite time > 0 s")
    target = config.fluid.target
    require_engine(target)  # one line before any work: the extra, and for 'gpu' cupy and a device
    drop_stale_kernels()
    with Signals(handle_signals) as signals:
        run = CoupledRun(config, initial_state)
        if target != "cpu":  # the same lattice, its kernel on the device
            run.lat = Lattice(run.grid.nx, run.grid.ny, run.grid.tau, target=target)
        rec = _Recorder(run)
        cpu0, error = clock(), None
        try:
            while run.t < t_stop - 0.5 * run.grid.dt:
                if signals.signum:
                    name = signal.Signals(signals.signum).name
                    error = SimulationError(
                        f"interrupted by {name} at t = {run.t:.6g} s", run.t, "signal", None
                    )
                    break
                run.step()
                rec.sample()
        except SimulationError as err:
            error = err
        complete = error is None and run.t >= 1.0 / config.frequency - 1e-9  # cycle metrics
        result = rec.result(complete, clock() - cpu0)
        if output is not None:
            result.to_netcdf(output)
        if error is not None and signals.signum:
            raise SimulationInterrupted(str(error), run.t, signals.signum, result)
        if error is not None:
            error.partial = result
            raise error
        return result


class _Recorder:
    """The samples of a coupled run: states and loads on the output grid, flow snapshots."""

    def __init__(self, run: CoupledRun):
        self.run = run
        c, g = run.config, run.grid
        self.every = max(1, int(round(c.simulation.output_interval / g.dt)))
        self.flow_every = max(1, int(round(c.fluid.flow_output_interval / g.dt)))
        self.n = 0
        self.T, self.Y, self.loads, self.power = [0.0], [run.y.copy()], [run.loads.copy()], [0.0]
        self.snap_t: list[float] = []
        self.snaps: list[np.ndarray] = []
        self.snap_x0: list[float] = []

    def sample(self) -> None:
        run = self.run
        self.n += 1
        if self.n % self.every == 0:
            self.T.append(run.t)
            self.Y.append(run.y.copy())
            self.loads.append(run.loads.copy())
            self.power.append(run.power_to_water())
        if self.n % self.flow_every == 0:
            k = run.config.fluid.flow_output_stride
            w = run.lat.vorticity() / run.grid.dt
            self.snaps.append(w[k // 2 :: k, k // 2 :: k].astype(np.float32))
            self.snap_t.append(run.t)
            self.snap_x0.append(run.x0)

    def result(self, complete: bool, cpu: float) -> Result:
        run = self.run
        g = run.grid
        attrs = {
            "fluid_engine": "lbmpy D2Q9 TRT, partially saturated cells",
            "flow_grid": f"{g.nx} x {g.ny}",
            "flow_dx": g.dx,
            "flow_dt": g.dt,
            "flow_tau": g.tau,
            "flow_steps": run.lat.steps,
            "cpu_time": cpu,
        }
        T, Y = np.array(self.T), np.array(self.Y).T
        result = make_result(run.sw, run.config, T, Y, attrs, complete)
        ds = result.dataset
        L = np.array(self.loads)  # (n_t, 3, N)
        cf = {"coordinates": "time link"}
        ds["hydro_force_x"] = (
            ("time", "link"),
            L[:, 0],
            {"units": "N", **cf, "long_name": "flow force on the link, x (per depth times 2a)"},
        )
        ds["hydro_force_y"] = (
            ("time", "link"),
            L[:, 1],
            {"units": "N", **cf, "long_name": "flow force on the link, y (per depth times 2a)"},
        )
        ds["hydro_torque"] = (
            ("time", "link"),
            L[:, 2],
            {"units": "N m", **cf, "long_name": "flow torque on the link about its midpoint"},
        )
        ds["power_to_water"] = (
            "time",
            np.array(self.power),
            {"units": "W", "long_name": "power delivered to the water"},
        )
        if self.snaps:
            ds = ds.merge(self._flow_dataset())
        return Result(ds, run.config) if not complete else _with_metrics(result, ds)

    def _flow_dataset(self) -> xr.Dataset:
        run, g = self.run, self.run.grid
        k = run.config.fluid.flow_output_stride
        w = np.array(self.snaps)
        xi = (np.arange(k // 2, g.nx, k) + 0.5) * g.dx
        yj = (np.arange(k // 2, g.ny, k) + 0.5) * g.dx - run.y_shift
        return xr.Dataset(
            {
                "vorticity": (
                    ("flow_time", "flow_x", "flow_y"),
                    w,
                    {
                        "units": "s-1",
                        "long_name": "vorticity of the flow",
                        "standard_name": "atmosphere_relative_vorticity",
                    },
                ),
                "flow_window_x0": (
                    "flow_time",
                    np.array(self.snap_x0),
                    {"units": "m", "long_name": "x of the window's left edge"},
                ),
            },
            coords={
                "flow_time": (
                    "flow_time",
                    np.array(self.snap_t),
                    {"units": "s", "axis": "T", "long_name": "time of the flow snapshot"},
                ),
                "flow_x": (
                    "flow_x",
                    xi,
                    {
                        "units": "m",
                        "axis": "X",
                        "long_name": "x in the window (add flow_window_x0)",
                    },
                ),
                "flow_y": ("flow_y", yj, {"units": "m", "axis": "Y", "long_name": "y"}),
            },
        )


def _with_metrics(result: Result, ds: xr.Dataset) -> Result:
    """The result with the extended dataset, keeping its metrics."""
    out = Result(ds, result.config)
    out._metrics = result._metrics
    return out
