"""The Navier-Stokes water's loads on the chain (``fluid.model = "navier_stokes"``, docs/fluid.md
"Navier-Stokes water"): a force term holding the flow's link forces and torques frozen over one
flow step, with the added-mass stabilisation of the partitioned coupling.

The flow (:mod:`.flow`, advanced by the driver) gives per link i the force F_i (N) and the torque
T_i about its midpoint (N m) of one step, per unit depth times the body height 2a (the 2-D slice).
At density ratio 1 the water's added mass exceeds the body's, so a force frozen from the last step
alone is unstable. The term therefore also carries an estimate of the lateral added mass per unit
length, ma_i (kg/m), inside the links' inertia (as the reactive term's, (R 6)), and the driver adds
the same mass times the last step's lateral link acceleration to the frozen force:
(m + Ma) a^{n+1} = F_flow^n + Ma a^n. With F_flow ~ F - Mtrue a^n this amplifies the coupling
error by (Ma - Mtrue) / (m + Ma) per step: stable for Ma > (Mtrue - m) / 2, i.e. for any
overestimate.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from .fluid import added_mass_blocks
from .term import COS, FX, FY, JT, M11, M12, M22, SIN, TAU, Term, f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

LAYER = 2.0  # cells of water on each side of the outline in the isotropic estimate

__all__ = [
    "HYDRO",
    "HydroParams",
    "covered_water",
    "navier_stokes_on",
    "outline_water",
    "stabilising_mass",
]


class HydroParams(NamedTuple):
    """The frozen flow loads; the arrays are written in place by the coupled driver."""

    on: bool  # fluid.enabled and fluid.model == 'navier_stokes'
    ma: np.ndarray  # (N,) stabilising lateral added mass per unit length (kg/m)
    mi: np.ndarray  # (N,) mass of the water the link's outline covers (kg), isotropic
    ji: np.ndarray  # (N,) its rotary inertia about the link's midpoint (kg m^2)
    fx: np.ndarray  # (N,) link force x (N): flow force plus the stabilisation's
    fy: np.ndarray  # (N,) link force y (N)
    tau: np.ndarray  # (N,) torque on the link angle (N m)
    ax: np.ndarray  # (N,) lagged link acceleration x (m/s^2) of the lateral stabilisation
    ay: np.ndarray  # (N,) lagged link acceleration y (m/s^2)


def stabilising_mass(sw: Swimmer) -> np.ndarray:
    """(N,) lateral added mass per unit length of the coupling's estimate (kg/m): the 2-D added
    mass of the body's chord moving broadside, 2 rho_f sqrt(s (l - s)) per unit depth (a flat plate
    of chord l: rho_f pi l^2 / 4 in all), times the height 2a and ``fluid.stabilising_mass``; an
    overestimate of every bending mode's (their added mass falls with the wavenumber)."""
    c = sw.config
    s, length = sw.s_link, c.body.length
    per_depth = 2.0 * c.fluid.density * np.sqrt(s * (length - s))
    return c.fluid.stabilising_mass * 2.0 * c.body.semi_height * per_depth


def navier_stokes_on(sw: Swimmer) -> bool:
    """Whether the swimmer's water is the Navier-Stokes flow (fluid on, model 'navier_stokes')."""
    f = sw.config.fluid
    return bool(f.enabled) and f.model == "navier_stokes"


def build_hydro(sw: Swimmer) -> HydroParams:
    """The term's parameters: the stabilising and covered-water masses where the flow is on
    (zeros otherwise), the frozen loads zero until the driver writes them."""
    on = navier_stokes_on(sw)
    ma = stabilising_mass(sw) if on else np.zeros(sw.n)
    mi, ji = covered_water(sw) if on else (np.zeros(sw.n), np.zeros(sw.n))
    z = np.zeros(sw.n)
    return HydroParams(on, f64(ma), f64(mi), f64(ji), f64(z), f64(z), f64(z), f64(z), f64(z))


def outline_water(sw: Swimmer) -> tuple[np.ndarray, np.ndarray]:
    """(N,) mass (kg) and rotary inertia about the midpoint (kg m^2) of the water inside each
    link's outline, the rectangle h x 2 b_i times the height 2a. The flow's force on the cells
    the outline covers is the hydrodynamic force less their inertia (the covered water is carried
    with the body), so the driver adds this inertia times the link's acceleration back."""
    c = sw.config
    mc = c.fluid.density * 2.0 * c.body.semi_height * 2.0 * sw.b_link * sw.h
    return mc, mc * (sw.h**2 + 4.0 * sw.b_link**2) / 12.0


def covered_water(sw: Swimmer) -> tuple[np.ndarray, ...]:
    """(N,) isotropic mass (kg) and rotary inertia about the midpoint (kg m^2) that the coupling
    carries implicitly and adds back lagged: the water inside each link's outline (the rectangle
    h x 2 b_i times the height 2a; the flow's force on the cells it covers includes minus their
    inertia) and the water of a layer of ``LAYER`` cells around it (the fluid a step's impulsive
    change of the wall velocity sets moving, along the link as well as across)."""
    c = sw.config
    dx = c.body.length / c.fluid.cells_per_length
    width = 2.0 * sw.b_link + 2.0 * LAYER * dx * c.fluid.stabilising_mass
    mi = c.fluid.density * 2.0 * c.body.semi_height * width * sw.h
    return mi, mi * (sw.h**2 + width**2) / 12.0


@njit(cache=True, error_model="numpy", inline="always")
def hydro_term(p, t, y, dy, ctx):
    """Add the frozen flow loads, and the stabilising added mass into the links' inertia. The
    lateral stabilisation's lagged force ma h n (n . a_lag) is projected on the link's current
    normal n = (-sin, cos), as its implicit counterpart in the inertia is: with the normal frozen
    at the step's start the two would differ by O(omega dt) of a force far larger than the
    swimmer's net thrust."""
    if p.on:
        kin, load, inertia, h = ctx.kin, ctx.load, ctx.inertia, ctx.h
        for i in range(ctx.n):
            s, c = kin[SIN, i], kin[COS, i]
            fn = p.ma[i] * h * (-s * p.ax[i] + c * p.ay[i])
            load[FX, i] += p.fx[i] - s * fn
            load[FY, i] += p.fy[i] + c * fn
            load[TAU, i] += p.tau[i]
        m = np.empty(ctx.n)
        j = np.empty(ctx.n)
        for i in range(ctx.n):
            m[i] = ctx.mass[i] + p.mi[i]
            j[i] = inertia[JT, i] + p.ji[i]
        m11, m12, m22, Jt = added_mass_blocks(m, j, kin[SIN], kin[COS], h, p.ma)
        for i in range(ctx.n):
            inertia[M11, i] = m11[i]
            inertia[M12, i] = m12[i]
            inertia[M22, i] = m22[i]
            inertia[JT, i] = Jt[i]


HYDRO = Term("hydro", HydroParams, hydro_term, build_hydro)
