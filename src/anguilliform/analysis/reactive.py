"""Momentum and energy budgets of a run with Lighthill's reactive fluid (docs/fluid.md, docs/model.md
"Reactive forces", (R 1)-(R 9)).

Everything is recomputed from the saved dataset (link angles, midpoint velocities, preferred
curvature), so the budgets of a result file are those of the run. Time series have shape (n_t,).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ..config import Config
from ..model import fluid as K
from ..model.swimmer import Swimmer

__all__ = ["budgets", "mechanical_states"]


def mechanical_states(ds: xr.Dataset, sw: Swimmer) -> np.ndarray:
    """The mechanical part of the state, (n_state, n_t) with zero muscle entries, from a dataset."""
    n = sw.n
    Y = np.zeros((sw.n_state, ds.sizes["time"]))
    Y[0], Y[1] = ds["x"].values[:, 0], ds["y"].values[:, 0]
    Y[2 : n + 2] = ds["phi"].values.T
    Y[n + 2], Y[n + 3] = ds["vx"].values[:, 0], ds["vy"].values[:, 0]
    Y[n + 4 : 2 * n + 4] = ds["omega"].values.T
    return Y


def internal_torques(ds: xr.Dataset, sw: Swimmer) -> np.ndarray:
    """tau (n_t, N): generalised internal torque on each link angle, tau_k = M_k - M_{k-1} (S 12-14)."""
    h = sw.h
    psi = ds["joint_angle"].values
    dpsi = np.diff(ds["omega"].values, axis=1)
    kappa = ds["preferred_curvature"].values
    mom = sw.EI * (psi / h - kappa)
    joint = sw.config.body.damping_target == "joint"
    if joint:
        mom = mom + sw.delta * dpsi / h
    nt = psi.shape[0]
    tau = np.zeros((nt, sw.n))
    tau[:, :-1] += mom
    tau[:, 1:] -= mom
    if not joint:
        tau -= sw.delta_link * ds["omega"].values / h
    return tau


def budgets(ds: xr.Dataset, config: Config) -> dict[str, Any]:
    """Momentum and power budgets along a run.

    Returns time series (n_t,):
    ``body_momentum`` and ``water_momentum`` (2, n_t) in kg m/s (R 2), ``tail_force`` (2, n_t) in N
    and ``resistive_force`` (2, n_t), the summed Taylor force, so that without other external
    forces d/dt(body + water momentum) = tail_force + resistive_force (R 8);
    ``internal_power`` = sum_i tau_i omega_i (W), ``resistive_power`` = sum_i h W_i . v_i (<= 0),
    ``tail_power`` = F_tail . v_tail = m_a u w^2 / 2 (<= 0 when the tail moves head first: minus the
    rate at which kinetic energy is shed into the wake), ``body_kinetic_energy`` and
    ``water_energy`` (J), so that d/dt(body + water kinetic energy) = internal + resistive + tail
    power (R 9) (internal_power contains the elastic, damping and active parts of the moment).
    """
    sw = Swimmer.from_config(config)
    Y = mechanical_states(ds, sw)
    n, h = sw.n, sw.h
    vx, vy = ds["vx"].values, ds["vy"].values
    phi = ds["phi"].values
    nt = phi.shape[0]
    fres = np.zeros((2, nt))
    pres = np.zeros(nt)
    if sw.resistive:
        f = config.fluid
        tl = 0 if f.tangential_law == "normal_velocity" else 1
        fx, fy = np.empty(n), np.empty(n)
        sin_phi, cos_phi = np.sin(phi), np.cos(phi)
        for k in range(nt):
            fx[:] = 0.0  # taylor_forces adds into them
            fy[:] = 0.0
            K.taylor_forces(vx[k], vy[k], sin_phi[k], cos_phi[k], h, f.density,
                            config.body.semi_height, f.normal_coefficient,
                            f.tangential_coefficient, f.viscosity, tl, fx, fy)  # fmt: skip
            fres[:, k] = fx.sum(), fy.sum()
            pres[k] = fx @ vx[k] + fy @ vy[k]
    tail = sw.tail_shedding(Y)
    m = sw.mass
    tau = internal_torques(ds, sw)
    om = ds["omega"].values
    return {
        "time": ds["time"].values,
        "body_momentum": np.array([(m * vx).sum(1), (m * vy).sum(1)]),
        "water_momentum": sw.water_momentum(Y),
        "tail_force": np.array([tail["fx"], tail["fy"]]),
        "resistive_force": fres,
        "internal_power": (tau * om).sum(1),
        "resistive_power": pres,
        "tail_power": tail["power"],
        "tail_normal_velocity": tail["w"],
        "tail_tangential_velocity": tail["u"],
        "body_kinetic_energy": ds["kinetic_energy"].values,
        "water_energy": sw.water_energy(Y),
    }
