"""The viscoelastic joints: bending stiffness and Kelvin–Voigt damping (spec §4, (S 12-14), (S 21)).

The moment at joint j is M_j = EI_j (psi_j / h - kappa_j) + delta_j dpsi_j / h, with kappa the
preferred curvature that the drive terms (prescribed curvature, muscles, CPG forcing) have summed
before this term runs; M_j turns link j by +M_j and link j+1 by -M_j, and M_0 = M_N = 0 (free
ends, (S 14)). With ``body.damping_target = "absolute"`` the damping acts on each link's absolute
angular velocity instead (docs/model.md §4).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from .state import mechanics_offsets
from .term import DPSI, KAPPA, OM, PSI, TAU, Samples, Term, f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = ["ELASTICITY", "ElasticParams", "elastic_joint_coefficients", "elastic_link_coefficient",
           "elastic_link_moments", "elastic_moments", "internal_torques"]  # fmt: skip


class ElasticParams(NamedTuple):
    """Stiffness and damping of the joints."""

    EI: np.ndarray  # (N-1,) bending stiffness at the joints (N m^2)
    delta: np.ndarray  # (N-1,) damping coefficient at the joints (N m^2 s)
    damp_abs: bool  # damping on the links' absolute angular velocities (body.damping_target)
    delta_link: np.ndarray  # (N,) damping coefficients per link, for damp_abs (N m^2 s)


def build(sw: Swimmer) -> ElasticParams:
    absolute = sw.config.body.damping_target == "absolute"
    return ElasticParams(f64(sw.EI), f64(sw.delta), bool(absolute), f64(sw.delta_link))


@njit(cache=True, error_model="numpy", inline="always")
def elastic_term(p, t, y, dy, ctx):
    """Add the joint moments' torques on the link angles into the TAU row, (S 12-13), (S 21)."""
    # fields bound to locals once: reading an array from a tuple costs a reference-count pair
    h, kin, load = ctx.h, ctx.kin, ctx.load
    tau, psi, dpsi, kappa, om = load[TAU], kin[PSI], kin[DPSI], load[KAPPA], kin[OM]
    EI, delta, delta_link, damp_abs = p.EI, p.delta, p.delta_link, p.damp_abs
    for j in range(EI.shape[0]):
        mom = EI[j] * (psi[j] / h - kappa[j])
        if not damp_abs:
            mom += delta[j] * dpsi[j] / h  # (S 13), (S 21)
        tau[j] += mom
        tau[j + 1] -= mom
    if damp_abs:
        for i in range(om.shape[0]):
            tau[i] -= delta_link[i] * om[i] / h


# ---- the joints' part of the W-methods' implicit operator T (numerics/wsolve.py) ----------------
# The moment M_j = EI_j (psi_j/h - kappa_j) + delta_j dpsi_j/h linearised: dM_j/dpsi_j = EI_j/h,
# dM_j/dpsi'_j = delta_j/h (or, damp_abs, -delta_link_i/h on each link's own rate), (S 13), (S 21).
@njit(cache=True, error_model="numpy", inline="always")
def elastic_joint_coefficients(p, h, hg, cj):
    """C_j = hg (hg EI_j + delta_j)/h of each joint (N-1) into cj (the delta term only with joint
    damping): the joint's share of S = A^T diag(C) A in (M + S) w = g (numerics/wsolve.py)."""
    EI, delta = p.EI, p.delta
    for j in range(EI.shape[0]):
        cj[j] = hg * hg * EI[j] / h
        if not p.damp_abs:
            cj[j] += hg * delta[j] / h


@njit(cache=True, error_model="numpy", inline="always")
def elastic_link_coefficient(p, h, hg, i):
    """The diagonal entry hg delta_link_i / h of link i with damping on absolute rates, else 0."""
    if p.damp_abs:
        return hg * p.delta_link[i] / h
    return 0.0


@njit(cache=True, error_model="numpy", inline="always")
def elastic_moments(p, n, h, hg, cj, b, tau):
    """Add the joint moments hg/h EI_j du_psi + C_j du_psi' of a right-hand side b of
    (I - hg T) u = b (u_q = b_q + hg u_v eliminated) to the torques tau (N) on the link angles;
    cj the joints' coefficients with every term's share."""
    iphi, _, _, iom, _ = mechanics_offsets(n)
    EI = p.EI
    hgh = hg / h
    for j in range(n - 1):
        mom = hgh * EI[j] * (b[iphi + j + 1] - b[iphi + j]) + cj[j] * (b[iom + j + 1] - b[iom + j])
        tau[j] += mom
        tau[j + 1] -= mom


@njit(cache=True, error_model="numpy", inline="always")
def elastic_link_moments(p, n, h, hg, b, tau):
    """With damping on absolute rates, add -hg/h delta_link_i b_omega_i to the torques tau (N)."""
    if p.damp_abs:
        iom = mechanics_offsets(n)[3]
        delta_link = p.delta_link
        hgh = hg / h
        for i in range(n):
            tau[i] -= hgh * delta_link[i] * b[iom + i]


def internal_torques(sw: Swimmer, samples: Samples) -> np.ndarray:
    """tau (n_t, N): the joints' torque on each link angle, tau_k = M_k - M_{k-1} (S 12-14),
    numpy over the samples (needs ``samples.kappa``): the kernel's law."""
    h = sw.h
    if samples.kappa is None:
        raise ValueError("internal_torques needs the samples' preferred curvature (kappa)")
    psi = np.diff(samples.phi, axis=1)
    dpsi = np.diff(samples.omega, axis=1)
    mom = sw.EI * (psi / h - samples.kappa)
    joint = sw.config.body.damping_target == "joint"
    if joint:
        mom = mom + sw.delta * dpsi / h
    tau = np.zeros((psi.shape[0], sw.n))
    tau[:, :-1] += mom
    tau[:, 1:] -= mom
    if not joint:
        tau -= sw.delta_link * samples.omega / h
    return tau


def variables(sw: Swimmer, samples: Samples) -> dict[str, tuple]:
    """The elastic energy sum_j EI_j (psi_j - h kappa_j)^2 / (2 h) (J), (time,)."""
    if samples.kappa is None:
        raise ValueError("the elastic energy needs the samples' preferred curvature (kappa)")
    psi = np.diff(samples.phi, axis=1)
    elastic = (sw.EI / (2 * sw.h) * (psi - sw.h * samples.kappa) ** 2).sum(1)
    return {"elastic_energy": (("time",), elastic, {"units": "J", "long_name": "elastic energy"})}


def budget(sw: Swimmer, samples: Samples) -> dict[str, np.ndarray]:
    """``internal_torque`` (n_t, N) in N m: elastic, damping and active moments (S 12-14)."""
    return {"internal_torque": internal_torques(sw, samples)}


ELASTICITY = Term("elasticity", ElasticParams, elastic_term, build, variables=variables,
                  budget=budget)  # fmt: skip
