"""Momentum and energy budgets of a run with Lighthill's reactive fluid (docs/fluid.md, docs/model.md
"Reactive forces", (R 1)-(R 9)).

Everything is recomputed from the saved dataset (link angles, midpoint velocities, preferred
curvature), so the budgets of a result file are those of the run. The force laws are the terms'
own (``Term.budget``: the elastic moments, Taylor's forces, the water's momentum, energy and tail
term); this module only gathers them. Time series have shape (n_t,).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ..config import Config
from ..model.rhs import term_budgets
from ..model.state import X1, Y1, mechanics_offsets
from ..model.swimmer import Swimmer
from ..model.term import Samples

__all__ = ["budgets", "mechanical_states"]


def mechanical_states(ds: xr.Dataset, sw: Swimmer) -> np.ndarray:
    """The mechanical part of the state, (n_state, n_t) with zero muscle entries, from a dataset."""
    phi, vx1, vy1, om, end = mechanics_offsets(sw.n)
    Y = np.zeros((sw.n_state, ds.sizes["time"]))
    Y[X1], Y[Y1] = ds["x"].values[:, 0], ds["y"].values[:, 0]
    Y[phi:vx1] = ds["phi"].values.T
    Y[vx1], Y[vy1] = ds["vx"].values[:, 0], ds["vy"].values[:, 0]
    Y[om:end] = ds["omega"].values.T
    return Y


def dataset_samples(ds: xr.Dataset, sw: Swimmer) -> Samples:
    """The :class:`~anguilliform.model.term.Samples` of a dataset (its mechanics and curvature)."""
    Y = mechanical_states(ds, sw)
    return Samples(ds["time"].values, Y, sw.unpack(Y), ds["phi"].values, ds["omega"].values,
                   ds["vx"].values, ds["vy"].values, ds["preferred_curvature"].values)  # fmt: skip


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
    Every other budget entry a term declares (``Term.budget``) is returned as well.
    """
    sw = Swimmer.from_config(config)
    samples = dataset_samples(ds, sw)
    terms = term_budgets(sw, samples)
    m = sw.mass
    vx, vy = samples.vx, samples.vy
    out = {
        "time": samples.T,
        "body_momentum": np.array([(m * vx).sum(1), (m * vy).sum(1)]),
        "water_momentum": terms.pop("water_momentum"),
        "tail_force": terms.pop("tail_force"),
        "resistive_force": terms.pop("resistive_force"),
        "internal_power": (terms.pop("internal_torque") * samples.omega).sum(1),
        "resistive_power": terms.pop("resistive_power"),
        "tail_power": terms.pop("tail_power"),
        "tail_normal_velocity": terms.pop("tail_normal_velocity"),
        "tail_tangential_velocity": terms.pop("tail_tangential_velocity"),
        "body_kinetic_energy": ds["kinetic_energy"].values,
        "water_energy": terms.pop("water_energy"),
    }
    return {**out, **terms}
