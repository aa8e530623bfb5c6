"""The W-matrix of the Rosenbrock-W method and its O(N) solve: the chain's stiffness and damping
and the muscles' stiff rates, folded into one banded system (docs/solvers.md). The terms' laws
are theirs (model/elasticity.py, model/muscle_drive.py); this module eliminates the chain."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.elasticity import (
    elastic_joint_coefficients,
    elastic_link_coefficient,
    elastic_link_moments,
    elastic_moments,
)
from ..model.muscle_drive import (
    N_COEF,
    N_EJ,
    muscle_joint_coefficients,
    muscle_moments,
    muscle_partials,
    muscle_update,
)
from ..model.state import mechanics_offsets

__all__ = ["N_COEF", "N_EJ", "chain_factor", "chain_solve", "muscle_partials", "w_factor",
           "w_workspace"]  # fmt: skip


@njit(cache=True, error_model="numpy")
def w_workspace(p):
    """The arrays of the W-matrix's factorisation (ab, xw) and its coefficients (coef, cj, ej), for
    :func:`w_factor` and :func:`chain_solve`; shapes as there."""
    n = p.chain.n
    nm = 2 * p.terms.muscles.act.shape[0]  # muscles, left and right
    nu = 3 * n - 2
    return (np.empty((nu, 7)), np.empty(nu), np.zeros((N_COEF, nm)), np.empty(n - 1),
            np.zeros((N_EJ, nm)))  # fmt: skip


@njit(cache=True, error_model="numpy")
def w_factor(t, y, p, hg, refresh, ab, coef, cj, ej):
    """Factor I - hg T at (t, y) (:func:`chain_factor`); with ``refresh`` (and muscles) the muscle
    rows of T are recomputed first (:func:`muscle_partials`), else the last ones are reused."""
    if refresh and p.terms.muscles.on:
        muscle_partials(t, y, p, coef)
    iphi, ivx1, _, _, _ = mechanics_offsets(p.chain.n)
    chain_factor(p, y[iphi:ivx1], hg, coef, cj, ej, ab)


@njit(cache=True, error_model="numpy")
def _joint_coefficients(p, hg, coef, cj, ej):
    """Per joint: C_j of (M + A^T diag(C) A) w = g (see :func:`chain_solve`), the elastic share
    first, then the active muscles' (with their elimination coefficients ej)."""
    el = p.terms.elasticity
    elastic_joint_coefficients(el, p.chain.h, hg, cj)
    muscle_joint_coefficients(p.terms.muscles, el.EI, hg, coef, cj, ej)


@njit(cache=True, error_model="numpy")
def chain_factor(p, phi, hg, coef, cj, ej, ab):
    """Assemble and LU-factor (in place, no pivoting) the matrix of (M(q) + S) w = g, in O(N).

    M(q) is the chain's mass matrix in the reduced coordinates (spec §3) and S = A^T diag(C) A,
    A the joint-angle differences, C_j = hg (hg EI_j + delta_j)/h plus the active muscles' share
    (:func:`_joint_coefficients`), hg = h gamma. Written as the Newton-Euler equations (S 10-12) at
    rest with the link accelerations a_i = (lambda_i - lambda_{i-1})/m_i eliminated; unknowns
    ordered link by link, alpha_i, (lambda_x, lambda_y)_i (joint forces): a band matrix of
    half-bandwidth 3 of the form [[A + S, -B^T], [B, P]] with A + S and P = B_a A_a^{-1} B_a^T
    positive definite, so its symmetric part is positive definite and elimination without pivoting
    is well defined. ab (3N - 2, 7): row r, column r + k - 3 at ab[r, k] (the diagonal of U stored
    as its reciprocal).
    """
    n, h, m, J, el = p.chain.n, p.chain.h, p.chain.m, p.chain.J, p.terms.elasticity
    _joint_coefficients(p, hg, coef, cj, ej)
    ab[:, :] = 0.0
    nj = n - 1
    uy1 = 0.5 * h * np.cos(phi[0])
    ux1 = -0.5 * h * np.sin(phi[0])
    rm1 = 1.0 / m[0]
    for i in range(n):
        ux, uy, rm = ux1, uy1, rm1
        if i < nj:
            ux1 = -0.5 * h * np.sin(phi[i + 1])
            uy1 = 0.5 * h * np.cos(phi[i + 1])
            rm1 = 1.0 / m[i + 1]
        r = 3 * i
        dg = J[i] + elastic_link_coefficient(el, h, hg, i)  # + 0.0 without absolute damping
        if i < nj:
            dg += cj[i]
            ab[r, 6] = -cj[i]
            ab[r, 4] = -ux
            ab[r, 5] = -uy
            # joint i: a_i + alpha_i u_i - a_{i+1} + alpha_{i+1} u_{i+1} = 0
            im = rm + rm1
            ab[r + 1, 2] = ux
            ab[r + 1, 3] = im
            ab[r + 1, 5] = ux1
            ab[r + 2, 1] = uy
            ab[r + 2, 3] = im
            ab[r + 2, 4] = uy1
            if i > 0:
                ab[r + 1, 0] = -rm
                ab[r + 2, 0] = -rm
            if i < nj - 1:
                ab[r + 1, 6] = -rm1
                ab[r + 2, 6] = -rm1
        if i > 0:
            dg += cj[i - 1]
            ab[r, 0] = -cj[i - 1]
            ab[r, 1] = -ux
            ab[r, 2] = -uy
        ab[r, 3] = dg
    nu = ab.shape[0]
    for k in range(nu):
        rpiv = 1.0 / ab[k, 3]
        ab[k, 3] = rpiv  # the reciprocal pivot is kept for the back substitution
        for i in range(k + 1, min(k + 4, nu)):
            lik = ab[i, k - i + 3] * rpiv
            ab[i, k - i + 3] = lik
            for jj in range(k + 1, min(k + 4, nu)):
                ab[i, jj - i + 3] -= lik * ab[k, jj - k + 3]


@njit(cache=True, error_model="numpy")
def chain_solve(p, hg, coef, cj, ej, ab, x, b, u):
    """u = (I - hg T)^{-1} b for the W-matrix T of :func:`rosw`, in O(N).

    T: q' = v exactly; v' = -M^{-1}(K q + D v) + M^{-1} A^T (dmom/dP) P (joint stiffness, damping
    (S 13, S 21) and muscle stress (S 37)); the muscle rows of :func:`muscle_partials`.
    The calcium pair of each muscle is solved first (2 x 2, independent of the mechanics); then
    eliminating u_q = b_q + hg u_v and each stress u_P = (b_P + hg (P_Caf u_Caf + P_psi du_q +
    P_psi' du_v)) / (1 - hg P_P) leaves (M + S) w = g for w = u_v - b_v, with g a generalised force on the link
    angles (torques of joint moments, (S 12-14)); ab from :func:`chain_factor`, x (3N - 2,) workspace.
    """
    n, h = p.chain.n, p.chain.h
    _, ivx1, ivy1, iom, _ = mechanics_offsets(n)
    nu = ab.shape[0]
    el, ms = p.terms.elasticity, p.terms.muscles
    x[:] = 0.0
    tau = x[::3]  # the rows of the link angles' equations: the torques g on them
    elastic_moments(el, n, h, hg, cj, b, tau)
    muscle_moments(ms, n, hg, coef, ej, b, tau)
    elastic_link_moments(el, n, h, hg, b, tau)
    # band substitutions row by row, the three neighbours carried in registers (the same
    # operations in the same order as column by column, without a store-load chain through x)
    xm3 = xm2 = xm1 = 0.0  # x[k-3], x[k-2], x[k-1]
    for k in range(nu):
        v = x[k]
        if k >= 3:
            v -= ab[k, 0] * xm3
        if k >= 2:
            v -= ab[k, 1] * xm2
        if k >= 1:
            v -= ab[k, 2] * xm1
        x[k] = v
        xm3, xm2, xm1 = xm2, xm1, v
    xp1 = xp2 = xp3 = 0.0  # x[k+1], x[k+2], x[k+3]
    for k in range(nu - 1, -1, -1):
        acc = x[k]
        if k + 1 < nu:
            acc -= ab[k, 4] * xp1
        if k + 2 < nu:
            acc -= ab[k, 5] * xp2
        if k + 3 < nu:
            acc -= ab[k, 6] * xp3
        v = acc * ab[k, 3]
        x[k] = v
        xp3, xp2, xp1 = xp2, xp1, v
    u[:] = b
    m0 = p.chain.m[0]
    u[ivx1] += x[1] / m0  # head link: m_1 a_1 = lambda_1 (S 10-11, S 14)
    u[ivy1] += x[2] / m0
    for i in range(n):
        u[iom + i] += x[3 * i]
    for i in range(ivx1):  # q = (x1, y1, phi) and its rates (vx1, vy1, omega) in the same order
        u[i] = b[i] + hg * u[ivx1 + i]
    muscle_update(ms, n, hg, coef, ej, b, u)
