"""The energy and momentum budgets of a run in Navier-Stokes water (docs/fluid.md, "Budgets"), from
the variables its dataset carries (:mod:`anguilliform.driver.coupled_budget`).

Energy, between two output times (J):

    W_int  = dKE_body + W_chain                      (the body: muscles, drive, elasticity, damping)
    W      = dKE_water + D_visc + D_boundary + E_sponge + R        (the water)

W_int, the work of the body's internal forces, is inferred from the chain's motion and the work
W_chain its links do on the water; W is the work the body's cells do on the lattice (the same
power at the flow step's body velocities: W_chain - W measures the coupling's lag). R is the
lattice's non-hydrodynamic loss, the closure's residual. Momentum (kg m/s): the body's change plus
the water's plus the impulse the sponge removed is zero but for the coupling's error.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

__all__ = ["budgets"]


def budgets(ds: xr.Dataset, t0: float | None = None, t1: float | None = None) -> dict[str, float]:
    """The budgets' terms between the output times nearest t0 and t1 (s; default the first and
    last sample) of a navier_stokes run's dataset ``ds``. Energies in J, momenta in kg m/s;
    ``energy_residual`` is R, ``energy_residual_fraction`` R / W, ``momentum_residual_x/_y``
    the sum of the changes and the sponge's impulse, ``momentum_residual_fraction`` its size
    against the largest momentum the body or the water held in the window (relative to t0)."""
    if "work_to_water" not in ds:
        raise ValueError("the dataset has no budgets: not a fluid.model = 'navier_stokes' run")
    t = ds.time.values
    i0 = 0 if t0 is None else int(np.argmin(np.abs(t - t0)))
    i1 = t.size - 1 if t1 is None else int(np.argmin(np.abs(t - t1)))
    if i1 <= i0:
        raise ValueError(f"t0 = {t0}, t1 = {t1}: need two output times in order")

    def d(name: str) -> float:
        v = ds[name].values
        return float(v[i1] - v[i0])

    out = {
        "work_to_water": d("work_to_water"),
        "work_to_water_chain": d("work_to_water_chain"),
        "water_kinetic_energy_change": d("water_kinetic_energy"),
        "body_kinetic_energy_change": d("kinetic_energy"),
        "viscous_dissipation": d("viscous_dissipation"),
        "boundary_dissipation": d("boundary_dissipation"),
        "sponge_energy": d("sponge_energy"),
    }
    out["internal_work"] = out["body_kinetic_energy_change"] + out["work_to_water_chain"]
    out["energy_residual"] = out["work_to_water"] - sum(
        out[k]
        for k in ("water_kinetic_energy_change", "viscous_dissipation", "boundary_dissipation",
                  "sponge_energy")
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
