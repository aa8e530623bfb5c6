"""The front door of a run in Navier-Stokes water: :func:`simulate_navier_stokes` steps a
:class:`~.coupled.CoupledRun` to ``simulation.t_end`` and makes the run's
:class:`~.result.Result`: the body's samples as every run's, plus the per-link hydrodynamic forces
and torques, the power delivered to the water, decimated vorticity and velocity snapshots (CF
attributes), the water's budgets (:mod:`.coupled_budget`) and the restart state
(:mod:`.coupled_restart`).
Interruptible (SIGINT/SIGTERM between flow steps) like every run.
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

import numpy as np
import xarray as xr

from ..config import Config
from ..model.flow import Lattice, require_engine
from ..numerics.kernel_cache import drop_stale_kernels
from .coupled import CoupledRun, clock, run_grid
from .coupled_budget import BUDGET_VARIABLES, Budget
from .coupled_restart import require_flow_state, restart_dataset, restore_state
from .errors import SimulationError, SimulationInterrupted
from .result import Result, make_result
from .signals import Signals

#: the long names' prefix of the loads and the power: each sample is their mean over the output
#: interval ending there (each flow step's loads held over the step), so that each sample times
#: the interval before it, summed, is the impulse the chain received, and for the power the work
#: of the loads at each step's end velocities (work_to_water_chain, over the step's motion, to
#: O(dt)); the trapezoid rule over the samples is exact only to O(dt); the first sample of a run
#: from rest is the state's own, of a restart the file's last
MEAN = "interval-mean "
#: the per-link loads' dataset variables, in the order of CoupledRun.loads' rows: name, units and
#: long name (after MEAN)
LOADS = (
    ("hydro_force_x", "N", "flow force on the link, x (per depth times 2a)"),
    ("hydro_force_y", "N", "flow force on the link, y (per depth times 2a)"),
    ("hydro_torque", "N m", "flow torque on the link about its midpoint"),
)

__all__ = ["refuse_restart_options", "simulate_navier_stokes"]


def refuse_restart_options(reference: bool, has_initial: bool, t_start: float) -> None:
    """Refuse what a run in Navier-Stokes water cannot do: the numpy reference and a start time
    other than 0 s (a restart continues from a result, its flow state included: ``initial``)."""
    if reference or t_start != 0.0:
        raise ValueError(
            f"fluid.model = 'navier_stokes' with reference = {reference}, initial = "
            f"{'a result' if has_initial else None}, t_start = {t_start} s: it runs "
            "from rest, initial_state or a result (initial) only (reference False, t_start 0)"
        )


def simulate_navier_stokes(
    config: Config,
    *,
    output: str | Path | None = None,
    initial_state: np.ndarray | None = None,
    handle_signals: bool = True,
    t_end: float | None = None,
    initial: Result | None = None,
) -> Result:
    """Integrate the swimmer of ``config`` (fluid.model = 'navier_stokes') from rest (or
    ``initial_state``, or ``initial``: a restart from a result of this model, its flow and
    coupling state included, module :mod:`.coupled_restart`) to ``t_end`` (s; default
    ``simulation.t_end``); raises as :func:`~.simulation.simulate`, an interrupt keeping (and
    writing) the samples so far and the restart state."""
    t_stop = config.simulation.t_end if t_end is None else float(t_end)
    if not (np.isfinite(t_stop) and t_stop > 0.0):
        raise ValueError(f"t_end = {t_end}: must be a finite time > 0 s")
    if initial is not None and initial_state is not None:
        raise ValueError("give initial_state or initial (a result to restart from), not both")
    if initial is not None:
        require_flow_state(initial.dataset)
    target = config.fluid.target
    require_engine(target)  # one line before any work: the extra, and for 'gpu' cupy and a device
    run_grid(config)  # the grid's and the step's checks, before any work
    drop_stale_kernels()
    with Signals(handle_signals) as signals:
        run = CoupledRun(config, initial_state)
        if target != "cpu":  # the same lattice, its kernel on the device
            g, fl = run.grid, config.fluid
            run.lat = Lattice(g.nx, g.ny, g.tau, target=target, collision=fl.collision,
                              solid_collision=fl.solid_collision)  # fmt: skip
        steps, sums = 0, None
        if initial is not None:
            steps = restore_state(run, initial.dataset)
            a = initial.dataset.attrs
            sums = {k[7:]: float(a[k]) for k in a if k.startswith("budget_")} or None
        stop = t_stop - 1e-6 * run.grid.dt  # the run ends at the first flow step at or after t_stop
        if run.t >= stop:
            raise ValueError(
                f"simulation.t_end = {t_stop} s: must exceed the restart's last time {run.t:g} s"
            )
        rec, t_first = Recorder(run, steps, sums), run.t
        if initial is not None:
            rec.continue_samples(initial.dataset)
        cpu0, wall0, error = clock(), time.perf_counter(), None
        try:
            while run.t < stop:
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
        # the cycle metrics need one cycle of samples
        complete = error is None and run.t - t_first >= 1.0 / config.frequency - 1e-9
        result = rec.result(complete, clock() - cpu0, time.perf_counter() - wall0)
        if output is not None:
            result.to_netcdf(output)
        if error is not None and signals.signum:
            raise SimulationInterrupted(str(error), run.t, signals.signum, result)
        if error is not None:
            error.partial = result
            raise error
        return result


class Recorder:
    """The samples of a coupled run: states and loads on the output grid, flow snapshots."""

    def __init__(self, run: CoupledRun, steps: int = 0, sums: dict[str, float] | None = None):
        self.run = run
        self.budget = Budget(run, sums)
        self.budgets = [self.budget.values()]
        c, g = run.config, run.grid
        self.every = max(1, int(round(c.simulation.output_interval / g.dt)))
        self.flow_every = max(1, int(round(c.fluid.flow_output_interval / g.dt)))
        self.n = self.n0 = steps  # flow steps since t = 0 (a restart's stay on the run's grid)
        self.T, self.Y, self.loads = [run.t], [run.y.copy()], [run.loads.copy()]
        self.power = [run.power_to_water()]
        # each flow step's loads (held over the step) and power, summed since the last sample:
        # a sample's loads and power are their means over the output interval ending there
        self.impulse, self.energy, self.t_mark = np.zeros_like(run.loads), 0.0, run.t
        self.passes = 0  # sub-iterations taken in all, this run's flow steps
        self.snap_t: list[float] = []
        self.snaps: list[np.ndarray] = []
        self.snaps_u: list[np.ndarray] = []  # (2, n_x, n_y) velocity (m/s) per snapshot
        self.snap_x0: list[float] = []

    def continue_samples(self, ds: xr.Dataset) -> None:
        """A restart's first sample: the loads and power of the file's last (their means over
        its last output interval). The continued samples equal the uninterrupted run's where the
        file ends on the output grid; else the continuation's first interval is shorter (the
        impulse it holds is the same)."""
        self.loads[0] = np.stack([ds[name].values[-1] for name, _, _ in LOADS])
        self.power[0] = float(ds["power_to_water"].values[-1])

    def keep(self) -> None:
        """Store the run's state and budgets now, and the loads' and power's means over the
        interval since the last sample, as an output sample."""
        run = self.run
        span = run.t - self.t_mark
        self.budgets.append(self.budget.values())
        self.T.append(run.t)
        self.Y.append(run.y.copy())
        self.loads.append(self.impulse / span)
        self.power.append(self.energy / span)
        self.impulse, self.energy, self.t_mark = np.zeros_like(run.loads), 0.0, run.t

    def sample(self) -> None:
        run = self.run
        self.n += 1
        self.passes += run.passes
        self.budget.step()
        self.impulse += run.loads * run.grid.dt
        self.energy += run.power_to_water() * run.grid.dt
        if self.n % self.every == 0:
            self.keep()
        if self.n % self.flow_every == 0:
            k = run.config.fluid.flow_output_stride
            w = run.lat.vorticity() / run.grid.dt
            self.snaps.append(w[k // 2 :: k, k // 2 :: k].astype(np.float32))
            u = run.lat.velocity()[k // 2 :: k, k // 2 :: k] * (run.grid.dx / run.grid.dt)
            self.snaps_u.append(np.moveaxis(u, -1, 0).astype(np.float32))
            self.snap_t.append(run.t)
            self.snap_x0.append(run.x0)

    def result(self, complete: bool, cpu: float, wall: float) -> Result:
        """The run's Result; ``cpu`` and ``wall`` its CPU and wall-clock times (s)."""
        run = self.run
        if run.t > self.T[-1]:  # the last flow step off the output grid is the last sample
            self.keep()
        g, sc = run.grid, run.lat.solid_collision
        engine = f"lbmpy D2Q9 {run.lat.collision.upper()}, partially saturated cells"
        engine += f" (solid collision {sc})"
        attrs = {
            "fluid_engine": engine,
            "flow_grid": f"{g.nx} x {g.ny}",
            "flow_dx": g.dx,
            "flow_dt": g.dt,
            "flow_tau": g.tau,
            "flow_density": run.config.fluid.density,  # lattice populations -> SI (kg/m^3)
            "flow_steps": run.lat.steps,
            "cpu_time": cpu,
            "wall_time_s": wall,
            "coupling_passes_per_step": self.passes / max(self.n - self.n0, 1),
        }
        T, Y = np.array(self.T), np.array(self.Y).T
        result = make_result(run.sw, run.config, T, Y, attrs, complete)
        ds = result.dataset
        L = np.array(self.loads)  # (n_t, 3, N)
        cf = {"coordinates": "time link"}
        for k, (name, units, long_name) in enumerate(LOADS):
            attrs_k = {"units": units, **cf, "long_name": MEAN + long_name}
            ds[name] = (("time", "link"), L[:, k], attrs_k)
        ds["power_to_water"] = (
            "time",
            np.array(self.power),
            {"units": "W", "long_name": MEAN + "power delivered to the water"},
        )
        if self.snaps:
            ds = ds.merge(self._flow_dataset())
        for name, (units, long_name) in BUDGET_VARIABLES.items():
            values = np.array([b[name] for b in self.budgets])
            ds[name] = ("time", values, {"units": units, "long_name": long_name})
        state = restart_dataset(run, self.n)
        state.attrs.update({f"budget_{k}": v for k, v in self.budget.sums.items()})
        ds = ds.merge(state)
        ds.attrs.update(state.attrs)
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
                        "long_name": "vorticity of the flow (z component, dv/dx - du/dy)",
                    },
                ),
                **{
                    f"flow_velocity_{ax}": (
                        ("flow_time", "flow_x", "flow_y"),
                        np.array(self.snaps_u)[:, i],
                        {"units": "m s-1", "long_name": f"velocity of the flow, {ax}"},
                    )
                    for i, ax in enumerate("xy")
                },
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
