"""The restart state of a run in Navier-Stokes water: what a :class:`~.coupled.CoupledRun`
carries from one flow step to the next, stored in the run's dataset at its last step and put
back into a new run, so that a run continued from its result file takes the same steps as the
uninterrupted one (tests/test_cfd_runs.py).

Stored: the lattice populations (``flow_populations``, (nx + 2, ny + 2, 9), lattice units, ghosts
included), the chain's state at the last flow step (``coupling_state``), the coupling's lagged
link velocities and accelerations, the flow's last loads, the integrator's carried state and
last step, the window's offset and the clock (attributes ``flow_*``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

if TYPE_CHECKING:
    from .coupled import CoupledRun

__all__ = ["has_flow_state", "require_flow_state", "restart_dataset", "restore_state"]

_ATTRS = {  # attribute -> CoupledRun attribute
    "flow_t_s": "t",
    "flow_window_x0_m": "x0",
    "flow_y_shift_m": "y_shift",
    "flow_chain_step_s": "h",
}


def has_flow_state(ds: xr.Dataset) -> bool:
    """Whether ``ds`` carries a Navier-Stokes run's restart state."""
    return "flow_populations" in ds and "coupling_state" in ds


def require_flow_state(ds: xr.Dataset) -> None:
    """A one-line error when ``ds`` has no Navier-Stokes restart state."""
    if not has_flow_state(ds):
        raise ValueError(
            "initial: the result has no flow state (not a fluid.model = 'navier_stokes' run);"
            " restart it with its own fluid.model"
        )


def restart_dataset(run: CoupledRun, outer_steps: int) -> xr.Dataset:
    """The restart state of ``run`` after ``outer_steps`` flow steps, as dataset variables and
    attributes (SI units, the populations in lattice units)."""
    row = ("coupling_row", "link")
    ds = xr.Dataset(
        {
            "flow_populations": (
                ("flow_gx", "flow_gy", "flow_q"),
                run.lat.f,
                {"units": "1", "long_name": "D2Q9 populations, lattice units (restart)"},
            ),
            "coupling_state": (
                "state",
                run.y,
                {"units": "1", "long_name": "chain state at the last flow step (restart)"},
            ),
            "coupling_velocity": (row, run.prev_v, {"units": "1", "long_name": "vx, vy, omega"}),
            "coupling_accel": (
                ("coupling_lag", *row),
                run.accel,
                {
                    "units": "1",
                    "long_name": "link accelerations x, y (m s-2), angular (rad s-2) of the last "
                    "two flow steps, newest first (restart)",
                },
            ),
            "coupling_loads": (row, run.loads, {"units": "1", "long_name": "fx, fy (N), T (N m)"}),
            "coupling_work": (
                "coupling_work_index",
                run.work,
                {"units": "1", "long_name": "the chain integrator's work array (restart)"},
            ),
        }
    )
    ds.attrs = {key: float(getattr(run, name)) for key, name in _ATTRS.items()}
    ds.attrs["flow_lattice_steps"] = int(run.lat.steps)
    ds.attrs["flow_collision"] = run.lat.collision
    ds.attrs["flow_solid_collision"] = int(run.lat.solid_collision)
    ds.attrs["flow_outer_steps"] = int(outer_steps)
    return ds


def restore_state(run: CoupledRun, ds: xr.Dataset) -> int:
    """Put the restart state of ``ds`` into the new ``run`` (built for the same configuration's
    grid); returns the number of flow steps taken before. A one-line error for a result without
    the flow state or from another grid."""
    require_flow_state(ds)
    f = ds["flow_populations"].values
    g = run.grid
    same = {"flow_dx": g.dx, "flow_dt": g.dt, "flow_tau": g.tau,
            "flow_density": run.config.fluid.density}  # fmt: skip
    bad = [k for k, v in same.items() if not np.isclose(float(ds.attrs.get(k, np.nan)), v)]
    if f.shape != run.lat.f.shape or bad:

        def values(vs: list) -> str:
            return ", ".join(f"{float(v):.6g}" for v in vs)

        raise ValueError(
            f"initial: the result's flow grid {ds.attrs.get('flow_grid')} (dx, dt, tau, density "
            f"{values([ds.attrs.get(k, np.nan) for k in same])}) differs from this "
            f"configuration's {g.nx} x {g.ny} ({values(list(same.values()))}); keep "
            "fluid.cells_per_length, box_length, box_width, lattice_viscosity, density and "
            "viscosity"
        )
    # the kernel: a result without these attributes ran the defaults (TRT, solid collision 1)
    kernel = (
        str(ds.attrs.get("flow_collision", "trt")),
        int(ds.attrs.get("flow_solid_collision", 1)),
    )
    if kernel != (run.lat.collision, run.lat.solid_collision):
        raise ValueError(
            f"initial: the result's lattice ran fluid.collision = {kernel[0]!r}, "
            f"fluid.solid_collision = {kernel[1]}; this configuration has "
            f"{run.lat.collision!r}, {run.lat.solid_collision}: keep both"
        )
    run.lat.f[...] = f
    run.lat.steps = int(ds.attrs["flow_lattice_steps"])
    run.y = ds["coupling_state"].values.copy()
    run.prev_v = ds["coupling_velocity"].values.copy()
    run.accel = ds["coupling_accel"].values.copy()
    run.a_lag = run.a_iter = run.accel[0]
    run.loads = ds["coupling_loads"].values.copy()
    run.work = ds["coupling_work"].values.copy()
    for key, name in _ATTRS.items():
        setattr(run, name, float(ds.attrs[key]))
    return int(ds.attrs["flow_outer_steps"])
