"""The energy and momentum budgets of a run in Navier-Stokes water (docs/fluid.md, "Budgets"), from
the variables its dataset carries (:mod:`anguilliform.driver.coupled_budget`).

Energy, between two output times (J):

    W_active = dE_el + D_body + W_int                 (the joints: (S 12-14), (S 37))
    W_int    = dKE_body + W_chain + R_body            (the chain's motion)
    W        = dKE_water + D_visc + D_boundary + E_sponge + R     (the water)

The muscles (and the prescribed drive) act through the preferred curvature kappa of the joints'
moment M_j = EI_j (psi_j / h - kappa_j): their work is W_active = -h sum_j int M_j dkappa_j/dt dt;
the elastic energy sum_j EI_j (psi_j - h kappa_j)^2 / (2 h) stores and the Kelvin-Voigt damping
dissipates D_body = int sum_j delta_j dpsi_j^2 / h dt; W_int = int sum_i tau_i omega_i dt is the
internal moments' work on the links (the elasticity term's own torques), integrated over the
output samples by the trapezoidal rule. W_chain is the work the links' loads do on the water
over the links' displacements in each flow step, W the work the body's cells do on the lattice
at the body velocities of the step's flow solve (the end-of-step iterate): W - W_chain is the
energy the operator split creates at the interface. R_body (the coupling's and the quadrature's
error) and R (the lattice's non-hydrodynamic loss) are the residuals. Momentum (kg m/s): the body's change plus
the water's plus the impulse the sponge removed is zero but for the coupling's error.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..config import Config
from ..model.elasticity import internal_torques
from ..model.swimmer import Swimmer
from .reactive import dataset_samples

__all__ = ["body_budget", "budgets"]


def body_budget(ds: xr.Dataset, config: Config, i0: int, i1: int) -> dict[str, float]:
    """The joints' terms between output samples i0 and i1 (J): ``active_work``,
    ``elastic_energy_change``, ``body_damping`` and ``internal_work`` (module docstring)."""
    sw = Swimmer.from_config(config)
    smp = dataset_samples(ds, sw)
    t, w = smp.T[i0 : i1 + 1], slice(i0, i1 + 1)
    p_int = (internal_torques(sw, smp) * smp.omega).sum(1)[w]
    psi, dpsi = np.diff(smp.phi, axis=1)[w], np.diff(smp.omega, axis=1)[w]
    kappa = np.asarray(smp.kappa)[w]
    moment = sw.EI * (psi / sw.h - kappa)
    p_active = -sw.h * (moment * np.gradient(kappa, t, axis=0)).sum(1)
    if config.body.damping_target == "joint":
        damping = (sw.delta * dpsi**2 / sw.h).sum(1)
    else:
        damping = (sw.delta_link * smp.omega[w] ** 2 / sw.h).sum(1)
    e_el = ds["elastic_energy"].values
    return {
        "active_work": float(np.trapezoid(p_active, t)),
        "elastic_energy_change": float(e_el[i1] - e_el[i0]),
        "body_damping": float(np.trapezoid(damping, t)),
        "internal_work": float(np.trapezoid(p_int, t)),
    }


def budgets(
    ds: xr.Dataset, config: Config, t0: float | None = None, t1: float | None = None
) -> dict[str, float]:
    """The budgets' terms between the output times nearest t0 and t1 (s; default the first and
    last sample) of a navier_stokes run's dataset ``ds`` with its ``config``. Energies in J,
    momenta in kg m/s; the body's terms of :func:`body_budget`; ``body_energy_residual`` is
    R_body, ``body_energy_residual_fraction`` R_body / W_int, ``total_energy_residual`` W_active
    less every sink and store of body and water (R + R_body but for the quadrature),
    ``energy_residual`` is R, ``energy_residual_fraction`` R / W, ``momentum_residual_x/_y``
    the sum of the changes and the sponge's impulse, ``momentum_residual_fraction`` its size
    against the largest momentum the body or the water held in the window (relative to t0). The
    water's side is exact per step, so the momentum residual is the chain's: the coupling's
    sub-iteration error, which falls as ``fluid.coupling_iterations`` grows (docs/fluid.md,
    "Budgets", "Against the coupling's passes")."""
    if "work_to_water" not in ds:
        raise ValueError("the dataset has no budgets: not a fluid.model = 'navier_stokes' run")
    t = ds.time.values
    i0 = 0 if t0 is None else int(np.argmin(np.abs(t - t0)))
    i1 = t.size - 1 if t1 is None else int(np.argmin(np.abs(t - t1)))
    if i1 <= i0:
        raise ValueError(f"t0 = {t0}, t1 = {t1}: need two output times in order")

    def d(name: str) -> float:
        if name == "interior_dissipation" and name not in ds:  # files written before the term
            return 0.0
        v = ds[name].values
        return float(v[i1] - v[i0])

    out = {
        "work_to_water": d("work_to_water"),
        "work_to_water_chain": d("work_to_water_chain"),
        "water_kinetic_energy_change": d("water_kinetic_energy"),
        "body_kinetic_energy_change": d("kinetic_energy"),
        "viscous_dissipation": d("viscous_dissipation"),
        "interior_dissipation": d("interior_dissipation"),
        "boundary_dissipation": d("boundary_dissipation"),
        "sponge_energy": d("sponge_energy"),
    }
    out.update(body_budget(ds, config, i0, i1))
    out["body_energy_residual"] = (
        out["internal_work"] - out["body_kinetic_energy_change"] - out["work_to_water_chain"]
    )
    out["body_energy_residual_fraction"] = out["body_energy_residual"] / out["internal_work"]
    out["total_energy_residual"] = out["active_work"] - sum(
        out[k]
        for k in ("elastic_energy_change", "body_damping", "body_kinetic_energy_change",
                  "water_kinetic_energy_change", "viscous_dissipation", "interior_dissipation",
                  "boundary_dissipation", "sponge_energy")
    )  # fmt: skip
    out["energy_residual"] = out["work_to_water"] - sum(
        out[k]
        for k in ("water_kinetic_energy_change", "viscous_dissipation", "interior_dissipation",
                  "boundary_dissipation", "sponge_energy")
    )  # fmt: skip
    out["energy_residual_fraction"] = out["energy_residual"] / out["work_to_water"]
    scale = 0.0
    for ax in ("x", "y"):
        pb = ds[f"momentum_{ax}"].values[i0 : i1 + 1]
        pw = ds[f"water_momentum_{ax}"].values[i0 : i1 + 1]
        out[f"body_momentum_change_{ax}"] = d(f"momentum_{ax}")
        out[f"water_momentum_change_{ax}"] = d(f"water_momentum_{ax}")
        out[f"sponge_impulse_{ax}"] = d(f"sponge_impulse_{ax}")
        out[f"momentum_residual_{ax}"] = (
            out[f"body_momentum_change_{ax}"]
            + out[f"water_momentum_change_{ax}"]
            + out[f"sponge_impulse_{ax}"]
        )
        scale = max(scale, float(np.abs(pb - pb[0]).max()), float(np.abs(pw - pw[0]).max()))
    res = np.hypot(out["momentum_residual_x"], out["momentum_residual_y"])
    out["momentum_residual_fraction"] = float(res / scale) if scale > 0 else 0.0
    return out
