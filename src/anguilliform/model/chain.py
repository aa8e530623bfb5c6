"""The chain of rigid links: its parameters, the kinematics of a state and the O(N) Newton–Euler
solve for the accelerations (spec §3, (S 9–14); reduced coordinates q = (x1, y1, phi)).

Midpoints follow from (S 9) by x_{i+1} = x_i + (h/2)(cos phi_i + cos phi_{i+1}), so that
inextensibility holds to rounding. The joint forces solve a block-tridiagonal (2x2) SPD system
(:func:`chain_accelerations`); the dense Lagrange form of the same equations is the numpy
reference path (``anguilliform.numerics.reference``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from .state import mechanics_offsets
from .term import f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = ["ChainParams", "chain_accelerations", "midpoint_kinematics", "midpoint_velocities"]


class ChainParams(NamedTuple):
    """The links' geometry and inertia (spec §2)."""

    n: int  # number of links N
    h: float  # link length (m)
    m: np.ndarray  # (N,) link masses (kg)
    J: np.ndarray  # (N,) link moments of inertia about their midpoints (kg m^2)


def build(sw: Swimmer) -> ChainParams:
    return ChainParams(int(sw.n), float(sw.h), f64(sw.mass), f64(sw.inertia))


def midpoint_kinematics(
    x1: np.ndarray, y1: np.ndarray, vx1: np.ndarray, vy1: np.ndarray, phi: np.ndarray,
    om: np.ndarray, h: float, axis: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Midpoint positions and velocities x, y, vx, vy (m, m/s) from (S 9) and its derivative.

    The one numpy form, for one state or for sampled states: ``phi``, ``om`` with the links along
    ``axis`` ((N,), (N, n_t) with axis 0, or the dataset's (n_t, N) with axis 1), the head's
    ``x1, y1, vx1, vy1`` () or (n_t,). r_{i+1} = r_i + (h/2)(t_i + t_{i+1}), summed as cumulative
    sums (the dataset's and the budgets' arithmetic); the rhs's compiled recursion
    :func:`midpoint_velocities` is the same law, summed link by link.
    """
    c, s = np.cos(phi), np.sin(phi)
    hh = 0.5 * h
    lo = (slice(None),) * axis + (slice(None, -1),)
    hi = (slice(None),) * axis + (slice(1, None),)
    zero = np.zeros((*phi.shape[:axis], 1, *phi.shape[axis + 1 :]))

    def along(first: np.ndarray, steps: np.ndarray) -> np.ndarray:
        """Link 1's quantity plus the summed half-link steps."""
        return np.expand_dims(first, axis) + np.concatenate(
            [zero, np.cumsum(steps, axis=axis)], axis=axis
        )

    x = along(x1, hh * (c[lo] + c[hi]))
    y = along(y1, hh * (s[lo] + s[hi]))
    vx = along(vx1, -hh * (s[lo] * om[lo] + s[hi] * om[hi]))
    vy = along(vy1, hh * (c[lo] * om[lo] + c[hi] * om[hi]))
    return x, y, vx, vy


@njit(cache=True, error_model="numpy")
def midpoint_velocities(vx1, vy1, s, c, om, h, vx, vy):
    """Midpoint velocities (m/s) from the head's and the angular velocities: (S 9) differentiated
    (the compiled recursion of the rhs; :func:`midpoint_kinematics` is its numpy form)."""
    vx[0] = vx1
    vy[0] = vy1
    for i in range(om.shape[0] - 1):
        vx[i + 1] = vx[i] - 0.5 * h * (s[i] * om[i] + s[i + 1] * om[i + 1])
        vy[i + 1] = vy[i] + 0.5 * h * (c[i] * om[i] + c[i + 1] * om[i + 1])


@njit(cache=True, error_model="numpy")
def chain_accelerations(n, h, m, m11, m12, m22, J, s, c, om, fx, fy, tau, dy):
    """Accelerations of the chain from applied link forces (fx, fy) and torques tau, in O(N).

    Link i has the symmetric 2x2 inverse translational mass Q_i = (m11, m12; m12, m22)
    (I/m_i for the bare body; (m_i I + mu_i n_i n_i^T)^-1 with the added mass mu_i of the reactive
    fluid, docs/model.md (R 6)) and rotary inertia J_i. u_i = (h/2)(-sin, cos) (torque arm of a
    force at its tail joint), r_i = (h/2)(cos, sin) (midpoint -> tail joint), P_i = u_i u_i^T / J_i.
    Joint k joins links k and k+1. With b_i^± = Q_i F_i ± u_i tau_i/J_i ∓ omega_i^2 r_i, the
    constraint rows are
    (P_k - Q_k) lam_{k-1} + (Q_k + Q_{k+1} + P_k + P_{k+1}) lam_k + (P_{k+1} - Q_{k+1}) lam_{k+1}
    = b_{k+1}^- - b_k^+, solved by block (2x2) forward elimination and back substitution.
    Writes a_1 into dy's vx1, vy1 entries and the angular accelerations into its omega block
    (:func:`~.state.mechanics_offsets`).
    With m12 all zero (isotropic links, no reactive fluid) Q F is evaluated as F / m, so that the
    resistive model's arithmetic, and its results, are those of the scalar-mass recursion.
    """
    nj = n - 1
    _, ivx1, ivy1, iom, _ = mechanics_offsets(n)
    aniso = False
    for i in range(n):
        if m12[i] != 0.0 or m11[i] != m22[i]:
            aniso = True
    ws = np.empty((10, n))  # one workspace for the recursion
    ux, uy = ws[0], ws[1]
    i11, i12, i22 = ws[2], ws[3], ws[4]  # D'^-1 of each joint (symmetric)
    e11, e12, e22 = ws[5], ws[6], ws[7]  # E_k = P_{k+1} - Q_{k+1}, joints k and k+1 (symmetric)
    r1, r2 = ws[8], ws[9]  # right-hand sides, eliminated
    # One forward pass over the joints: link b = k + 1's quantities are formed once and carried as
    # link a of the next joint; D'_k = D_k - E D'^-1 E, r'_k = r_k - E D'^-1 r'_{k-1}.
    pa11 = pa12 = pa22 = bpx = bpy = 0.0
    for i in range(n):
        # link i: Q_i F_i, u_i, P_i = u_i u_i^T / J_i, b_i^- and b_i^+
        if aniso:
            gx = m11[i] * fx[i] + m12[i] * fy[i]
            gy = m12[i] * fx[i] + m22[i] * fy[i]
        else:
            gx = fx[i] / m[i]
            gy = fy[i] / m[i]
        ux[i] = -0.5 * h * s[i]
        uy[i] = 0.5 * h * c[i]
        rx = 0.5 * h * c[i]
        ry = 0.5 * h * s[i]
        pb11 = ux[i] * ux[i] / J[i]
        pb12 = ux[i] * uy[i] / J[i]
        pb22 = uy[i] * uy[i] / J[i]
        tqx = ux[i] * tau[i] / J[i]
        tqy = uy[i] * tau[i] / J[i]
        cx = om[i] * om[i] * rx
        cy = om[i] * om[i] * ry
        if i > 0:
            k, a = i - 1, i - 1  # joint k between links a and i
            d11 = m11[a] + m11[i] + pa11 + pb11
            d12 = m12[a] + m12[i] + pa12 + pb12
            d22 = m22[a] + m22[i] + pa22 + pb22
            v1 = (gx - tqx + cx) - bpx  # b_i^- - b_a^+
            v2 = (gy - tqy + cy) - bpy
            if k > 0:
                q11, q12, q22 = i11[k - 1], i12[k - 1], i22[k - 1]
                a11, a12, a22 = e11[k - 1], e12[k - 1], e22[k - 1]
                # W = E D'^-1 (E, D'^-1 symmetric)
                w11 = a11 * q11 + a12 * q12
                w12 = a11 * q12 + a12 * q22
                w21 = a12 * q11 + a22 * q12
                w22 = a12 * q12 + a22 * q22
                d11 -= w11 * a11 + w12 * a12
                d12 -= w11 * a12 + w12 * a22
                d22 -= w21 * a12 + w22 * a22
                v1 -= w11 * r1[k - 1] + w12 * r2[k - 1]
                v2 -= w21 * r1[k - 1] + w22 * r2[k - 1]
            r1[k] = v1
            r2[k] = v2
            det = d11 * d22 - d12 * d12
            i11[k] = d22 / det
            i12[k] = -d12 / det
            i22[k] = d11 / det
            e11[k] = pb11 - m11[i]
            e12[k] = pb12 - m12[i]
            e22[k] = pb22 - m22[i]
        pa11, pa12, pa22 = pb11, pb12, pb22
        bpx = gx + tqx - cx
        bpy = gy + tqy - cy
    lx, ly = r1, r2  # back substitution in place: lam_k overwrites r'_k
    for k in range(nj - 1, -1, -1):
        v1, v2 = r1[k], r2[k]
        if k < nj - 1:
            v1 -= e11[k] * lx[k + 1] + e12[k] * ly[k + 1]
            v2 -= e12[k] * lx[k + 1] + e22[k] * ly[k + 1]
        lx[k] = i11[k] * v1 + i12[k] * v2
        ly[k] = i12[k] * v1 + i22[k] * v2
    # link 1 (head): only its tail joint
    gx0 = fx[0]
    gy0 = fy[0]
    if nj > 0:
        gx0 += lx[0]
        gy0 += ly[0]
    if aniso:
        dy[ivx1] = m11[0] * gx0 + m12[0] * gy0
        dy[ivy1] = m12[0] * gx0 + m22[0] * gy0
    else:
        dy[ivx1] = gx0 / m[0]
        dy[ivy1] = gy0 / m[0]
    for i in range(n):
        tx = 0.0
        ty = 0.0
        if i < nj:
            tx += lx[i]
            ty += ly[i]
        if i > 0:
            tx += lx[i - 1]
            ty += ly[i - 1]
        dy[iom + i] = (tau[i] + ux[i] * tx + uy[i] * ty) / J[i]
