"""The labelled CF-1.10 dataset of a run (:func:`build_dataset`) and the global attributes of every
file the package writes (:func:`cf_global_attributes`).

Variables of the dataset and their units: docs/metrics.md. Shapes: links ``(N,)``, joints
``(N-1,)``, muscles ``(2, N-1)`` (side, joint), time series ``(n_times, ...)``.
"""

from __future__ import annotations

import datetime as _dt
from typing import Any

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline

from .._version import __version__, provenance
from ..model.chain import midpoint_kinematics
from ..model.rhs import sample_states, term_variables
from ..model.state import FINAL_STATE
from ..model.swimmer import Swimmer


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
