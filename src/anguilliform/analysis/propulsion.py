"""Propulsion of a run, for every fluid model (docs/three_fluids.md, "Definitions"): the water's
force on each link, the thrust, the power delivered to the water, Froude efficiency, cost of
transport, the acceleration from rest and where along the body the muscles do positive and
negative work.

Definitions (last full cycle, :func:`~.swimming.last_cycle`; U the swimming speed in m/s, e the
unit direction of the centre of mass's displacement over that cycle):

* thrust T(t) = sum_i max(0, F_i . e) (N): the forward parts of the water's force on the links
  (a self-propelled body has no unique thrust/drag split; this is the per-link one);
* power to the water P(t) = -sum_i (F_i . v_i + tau_i omega_i) (W);
* Froude efficiency eta = U <T> / <P> (-), <.> the mean over the cycle;
* cost of transport COT = W+ / (m d) (J kg^-1 m^-1): the muscles' positive work over the cycle
  per body mass m and distance d travelled in it (negative work is not recovered);
* acceleration from rest a0 = 2 d_1 / T^2 (BL/s^2), d_1 the centre of mass's displacement over
  the first cycle of period T (the mean acceleration of a uniform start).

Forces: Taylor's (the kernel's :func:`~anguilliform.model.fluid.taylor_forces`); the reactive
fluid's velocity terms (:func:`~anguilliform.model.fluid.reactive_forces`) plus its added-mass
inertia -m_a h n (n . a) and -m_a h^3/12 alpha, with the link accelerations a, alpha by central
differences of the saved velocities (second order in the output interval); Navier-Stokes: the
flow's saved per-link loads and power (``hydro_force_x``, ``hydro_force_y``, ``hydro_torque``,
``power_to_water``; each sample their mean over the output interval ending there). Arrays are (n_t, N), links last.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import xarray as xr

from ..config import Config
from ..model.fluid import build_taylor, reactive_forces, taylor_forces
from ..model.swimmer import Swimmer
from .swimming import STILL, _window, last_cycle

__all__ = [
    "REGIONS",
    "acceleration_from_rest",
    "fluid_loads",
    "propulsion_metrics",
    "work_by_region",
]

#: Body regions (fractions of the length) for the work along the body.
REGIONS = {"front": (0.0, 1 / 3), "middle": (1 / 3, 2 / 3), "rear": (2 / 3, 1.0)}


def fluid_loads(ds: xr.Dataset, config: Config) -> tuple[np.ndarray, ...]:
    """The water's force (x, y, N) and torque (N m) on every link at every sample, (n_t, N) each."""
    if "hydro_force_x" in ds:
        return ds["hydro_force_x"].values, ds["hydro_force_y"].values, ds["hydro_torque"].values
    sw = Swimmer.from_config(config)
    vx, vy, phi, om = (ds[k].values for k in ("vx", "vy", "phi", "omega"))
    nt, n = phi.shape
    fx, fy, tq = np.zeros((nt, n)), np.zeros((nt, n)), np.zeros((nt, n))
    s, c = np.sin(phi), np.cos(phi)
    p = build_taylor(sw)
    for k in range(nt):
        if sw.resistive:
            taylor_forces(vx[k], vy[k], s[k], c[k], sw.h, p.rho_f, p.a, p.cn, p.ct, p.mu, p.tlaw,
                          fx[k], fy[k])  # fmt: skip
        if sw.reactive:
            reactive_forces(vx[k], vy[k], om[k], s[k], c[k], sw.h, sw.added_mass, fx[k], fy[k],
                            tq[k])  # fmt: skip
    if sw.reactive and nt >= 3:
        t = ds["time"].values
        ax, ay, al = (np.gradient(v, t, axis=0) for v in (vx, vy, om))
        mu = sw.added_mass * sw.h
        an = -s * ax + c * ay  # n . a, n = (-sin, cos)
        fx += mu * an * s
        fy -= mu * an * c
        tq -= mu * sw.h**2 / 12.0 * al
    return fx, fy, tq


def _power_to_water(ds: xr.Dataset, loads: tuple[np.ndarray, ...]) -> np.ndarray:
    if "power_to_water" in ds:
        return ds["power_to_water"].values
    fx, fy, tq = loads
    return -(fx * ds["vx"].values + fy * ds["vy"].values + tq * ds["omega"].values).sum(1)


def acceleration_from_rest(ds: xr.Dataset, config: Config) -> float | None:
    """a0 = 2 d_1 / T^2 (BL/s^2), d_1 the centre of mass's displacement over the first cycle."""
    t, period = ds["time"].values, 1.0 / config.frequency
    if t[-1] - t[0] < period - 1e-9:
        return None
    d = [np.interp(t[0] + period, t, ds[k].values) - ds[k].values[0] for k in ("com_x", "com_y")]
    return float(2.0 * math.hypot(*d) / period**2 / config.body.length)


def work_by_region(ds: xr.Dataset, config: Config) -> dict[str, float]:
    """Positive and negative muscle work (J, both sides) over the last cycle in each region of
    :data:`REGIONS`: keys ``work_positive_front`` ... ``work_negative_rear``; empty without muscles."""
    if "work_positive_per_joint" not in ds:
        return {}
    s = ds["s_joint"].values / config.body.length
    pos = ds["work_positive_per_joint"].values.sum(0)
    neg = ds["work_negative_per_joint"].values.sum(0)
    out = {}
    for name, (lo, hi) in REGIONS.items():
        inside = (s >= lo) & (s < hi) if hi < 1 else (s >= lo)
        out[f"work_positive_{name}"] = float(pos[inside].sum())
        out[f"work_negative_{name}"] = float(neg[inside].sum())
    return out


def propulsion_metrics(ds: xr.Dataset, config: Config, metrics: dict[str, Any]) -> dict[str, Any]:
    """Thrust (N), power to the water (W), Froude efficiency, cost of transport (J/(kg m)),
    acceleration from rest (BL/s^2) and the work by region (module doc); None where undefined
    (no fluid, no full cycle, no swimming: a displacement below swimming.STILL body lengths)."""
    out: dict[str, Any] = {"acceleration_from_rest": acceleration_from_rest(ds, config)}
    out |= work_by_region(ds, config)
    keys = ("thrust", "power_to_water", "froude_efficiency", "cost_of_transport")
    out |= dict.fromkeys(keys)
    try:
        t0, t1 = last_cycle(ds, config)
    except ValueError:
        return out
    t = ds["time"].values
    w = _window(t, t0, t1)
    u = metrics.get("swim_speed")
    period, length = t1 - t0, config.body.length
    d = np.array([np.interp(t1, t, ds[k].values) - np.interp(t0, t, ds[k].values)
                  for k in ("com_x", "com_y")])  # fmt: skip
    dist = float(np.hypot(*d))
    w_pos = metrics.get("work_positive")
    if dist <= STILL * length:  # no swimming (no fluid): no cost of transport, no thrust
        return out
    if w_pos is not None:
        mass = float(Swimmer.from_config(config).mass.sum())
        out["cost_of_transport"] = float(w_pos / (mass * dist))
    if not config.fluid.enabled or u is None:
        return out
    loads = fluid_loads(ds, config)
    e = d / dist
    thrust = np.clip(loads[0] * e[0] + loads[1] * e[1], 0.0, None).sum(1)
    power = _power_to_water(ds, loads)
    t_mean = float(np.trapezoid(thrust[w], t[w]) / period)
    p_mean = float(np.trapezoid(power[w], t[w]) / period)
    out["thrust"], out["power_to_water"] = t_mean, p_mean
    if p_mean > 0:
        out["froude_efficiency"] = float(u * length * t_mean / p_mean)
    return out
