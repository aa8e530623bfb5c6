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

from .term import f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = ["ChainParams", "chain_accelerations", "midpoint_velocities"]


class ChainParams(NamedTuple):
    """The links' geometry and inertia (spec §2)."""

    n: int  # number of links N
    h: float  # link length (m)
    m: np.ndarray  # (N,) link masses (kg)
    J: np.ndarray  # (N,) link moments of inertia about their midpoints (kg m^2)


def build(sw: Swimmer) -> ChainParams:
    return ChainParams(int(sw.n), float(sw.h), f64(sw.mass), f64(sw.inertia))


@njit(cache=True)
def midpoint_velocities(vx1, vy1, s, c, om, h, vx, vy):
    """Midpoint velocities (m/s) from the head's and the angular velocities: (S 9) differentiated."""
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
    Writes a_1 into dy[n+2], dy[n+3] and the angular accelerations into dy[n+4 : 2n+4].
    With m12 all zero (isotropic links, no reactive fluid) Q F is evaluated as F / m, so that the
    resistive model's arithmetic, and its results, are those of the scalar-mass recursion.
    """
    nj = n - 1
    aniso = False
    for i in range(n):
        if m12[i] != 0.0 or m11[i] != m22[i]:
            aniso = True
    ws = np.empty((19, n))  # one workspace for the recursion
    gx, gy = ws[17], ws[18]  # Q_i F_i
    for i in range(n):
        if aniso:
            gx[i] = m11[i] * fx[i] + m12[i] * fy[i]
            gy[i] = m12[i] * fx[i] + m22[i] * fy[i]
        else:
            gx[i] = fx[i] / m[i]
            gy[i] = fy[i] / m[i]
    ux, uy, rx, ry = ws[0], ws[1], ws[2], ws[3]
    for i in range(n):
        ux[i] = -0.5 * h * s[i]
        uy[i] = 0.5 * h * c[i]
        rx[i] = 0.5 * h * c[i]
        ry[i] = 0.5 * h * s[i]
    # modified diagonal blocks (symmetric: d11, d12, d22) and right-hand sides
    d11, d12, d22, r1, r2 = ws[4], ws[5], ws[6], ws[7], ws[8]
    for k in range(nj):
        a, b = k, k + 1
        pa11 = ux[a] * ux[a] / J[a]
        pa12 = ux[a] * uy[a] / J[a]
        pa22 = uy[a] * uy[a] / J[a]
        pb11 = ux[b] * ux[b] / J[b]
        pb12 = ux[b] * uy[b] / J[b]
        pb22 = uy[b] * uy[b] / J[b]
        d11[k] = m11[a] + m11[b] + pa11 + pb11
        d12[k] = m12[a] + m12[b] + pa12 + pb12
        d22[k] = m22[a] + m22[b] + pa22 + pb22
        # b_a^+ and b_b^-
        bpx = gx[a] + ux[a] * tau[a] / J[a] - om[a] * om[a] * rx[a]
        bpy = gy[a] + uy[a] * tau[a] / J[a] - om[a] * om[a] * ry[a]
        bmx = gx[b] - ux[b] * tau[b] / J[b] + om[b] * om[b] * rx[b]
        bmy = gy[b] - uy[b] * tau[b] / J[b] + om[b] * om[b] * ry[b]
        r1[k] = bmx - bpx
        r2[k] = bmy - bpy
    # off-diagonal block between joints k and k+1 (through link k+1): E = P_{k+1} - Q_{k+1}
    e11, e12, e22 = ws[9], ws[10], ws[11]
    for k in range(nj - 1):
        b = k + 1
        e11[k] = ux[b] * ux[b] / J[b] - m11[b]
        e12[k] = ux[b] * uy[b] / J[b] - m12[b]
        e22[k] = uy[b] * uy[b] / J[b] - m22[b]
    # forward elimination: D'_k = D_k - E D'^-1 E, r'_k = r_k - E D'^-1 r'_{k-1}
    i11, i12, i22 = ws[12], ws[13], ws[14]
    for k in range(nj):
        if k > 0:
            q11, q12, q22 = i11[k - 1], i12[k - 1], i22[k - 1]
            a11, a12, a22 = e11[k - 1], e12[k - 1], e22[k - 1]
            # W = E D'^-1 (E, D'^-1 symmetric)
            w11 = a11 * q11 + a12 * q12
            w12 = a11 * q12 + a12 * q22
            w21 = a12 * q11 + a22 * q12
            w22 = a12 * q12 + a22 * q22
            d11[k] -= w11 * a11 + w12 * a12
            d12[k] -= w11 * a12 + w12 * a22
            d22[k] -= w21 * a12 + w22 * a22
            r1[k] -= w11 * r1[k - 1] + w12 * r2[k - 1]
            r2[k] -= w21 * r1[k - 1] + w22 * r2[k - 1]
        det = d11[k] * d22[k] - d12[k] * d12[k]
        i11[k] = d22[k] / det
        i12[k] = -d12[k] / det
        i22[k] = d11[k] / det
    lx, ly = ws[15], ws[16]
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
        dy[n + 2] = m11[0] * gx0 + m12[0] * gy0
        dy[n + 3] = m12[0] * gx0 + m22[0] * gy0
    else:
        dy[n + 2] = gx0 / m[0]
        dy[n + 3] = gy0 / m[0]
    for i in range(n):
        tx = 0.0
        ty = 0.0
        if i < nj:
            tx += lx[i]
            ty += ly[i]
        if i > 0:
            tx += lx[i - 1]
            ty += ly[i - 1]
        dy[n + 4 + i] = (tau[i] + ux[i] * tx + uy[i] * ty) / J[i]
