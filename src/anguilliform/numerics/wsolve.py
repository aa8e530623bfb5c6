"""The W-matrix of the Rosenbrock-W method and its O(N) solve: the chain's stiffness and damping
and the muscles' stiff rates, folded into one banded system (docs/solvers.md)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.cpg import cpg_stimulus
from ..model.muscle import _muscle_point

N_COEF = 8  # rows of the muscle partials (muscle_partials)
N_EJ = 6  # rows of the per-muscle elimination coefficients (_joint_coefficients)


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
    chain_factor(p, y[2 : p.chain.n + 2], hg, coef, cj, ej, ab)


@njit(cache=True, error_model="numpy")
def muscle_partials(t, y, p, coef):
    """Partial derivatives of each muscle's rates at (t, y), by forward differences, into coef
    (N_COEF, 2 n_act): dCa'/dCa, dCaf'/dCaf, dP'/dP, dP'/dpsi, dP'/dpsi' (psi: its joint's angle),
    dCa'/dCaf, dCaf'/dCa, dP'/dCaf.

    They are the muscle rows of the W-matrix T: the series elastic element makes the stress a stiff
    spring on the joint while the muscle is active ((S 27-35) through (S 36)); the calcium pair
    (S 33-34) and its drive of the stress (S 29-32) complete the chain calcium -> stress -> joint
    moment (S 37), so that the stress reaching the stiff joints is implicit in every stage.
    """
    ms = p.terms.muscles
    n, h, act, stim, mpar, w, L0, scale = (
        p.chain.n, p.chain.h, ms.act, p.stim, ms.mpar, ms.w, ms.L0, ms.scale,
    )  # fmt: skip
    nact = act.shape[0]
    nm = 2 * nact
    base = ms.off
    if p.terms.cpg.on:  # the stimulus is a function of the oscillator phases (docs/cpg.md)
        stim = np.empty(nm)
        off = p.terms.cpg.off
        cpg_stimulus(y[off : off + nact], p.terms.cpg.duty, stim)
    eps = 1e-7
    for k in range(nact):
        j = act[k]
        psi = y[3 + j] - y[2 + j]
        dpsi = y[n + 5 + j] - y[n + 4 + j]
        ch = np.cos(0.5 * psi)
        sh = np.sin(0.5 * psi)
        for side in range(2):
            sg = 1.0 if side == 0 else -1.0  # left: L = h cos + 2 w sin (S 36); right: minus
            arm = -0.5 * h * sh + sg * w[k] * ch
            lx = L0 + scale * L0 * ((h * ch + sg * 2.0 * w[k] * sh) / h - 1.0)
            vx = scale * L0 * arm * dpsi / h
            dl_dpsi = scale * L0 * arm / h
            dv_dpsi = scale * L0 * (-0.25 * h * ch - 0.5 * sg * w[k] * sh) * dpsi / h
            i = side * nact + k
            ca, caf, pp = y[base + i], y[base + nm + i], y[base + 2 * nm + i]
            st = stim[i]
            r0, r1, r2 = _muscle_point(ca, caf, pp, lx, vx, st, mpar)
            dca = eps * max(1.0, abs(ca))
            q0, q1, _ = _muscle_point(ca + dca, caf, pp, lx, vx, st, mpar)
            coef[0, i] = (q0 - r0) / dca
            coef[6, i] = (q1 - r1) / dca
            dcf = eps * max(1.0, abs(caf))
            q0, q1, q2 = _muscle_point(ca, caf + dcf, pp, lx, vx, st, mpar)
            coef[1, i] = (q1 - r1) / dcf
            coef[5, i] = (q0 - r0) / dcf
            coef[7, i] = (q2 - r2) / dcf
            dp = eps * max(mpar[12], abs(pp))  # P0
            coef[2, i] = (_muscle_point(ca, caf, pp + dp, lx, vx, st, mpar)[2] - r2) / dp
            dlx = eps * max(1e-3, abs(lx))
            p_l = (_muscle_point(ca, caf, pp, lx + dlx, vx, st, mpar)[2] - r2) / dlx
            dvx = eps * max(1e-3, abs(vx))
            p_v = (_muscle_point(ca, caf, pp, lx, vx + dvx, st, mpar)[2] - r2) / dvx
            coef[3, i] = p_l * dl_dpsi + p_v * dv_dpsi
            coef[4, i] = p_v * dl_dpsi


@njit(cache=True, error_model="numpy")
def _joint_coefficients(p, hg, coef, cj, ej):
    """Per joint: C_j of (M + A^T diag(C) A) w = g (see :func:`chain_solve`); per muscle, ej (N_EJ,
    2 n_act): its moment per unit stress e (mom_j = EI_j (psi_j/h - kappa_j), kappa from (S 37)),
    1/(1 - hg dP'/dP), and the inverse of the calcium pair's 2 x 2 block I - hg [[dCa'/dCa,
    dCa'/dCaf], [dCaf'/dCa, dCaf'/dCaf]] (rows 2-5: i00, i01, i10, i11)."""
    n, h, EI, delta, damp_abs, act, gain = (
        p.chain.n, p.chain.h, p.terms.elasticity.EI, p.terms.elasticity.delta, p.terms.elasticity.damp_abs, p.terms.muscles.act, p.terms.muscles.gain,
    )  # fmt: skip
    for j in range(n - 1):
        cj[j] = hg * hg * EI[j] / h
        if not damp_abs:
            cj[j] += hg * delta[j] / h
    nact = act.shape[0]
    for k in range(nact):
        j = act[k]
        for side in range(2):
            i = side * nact + k
            e = EI[j] * gain[0, k] if side == 0 else -EI[j] * gain[1, k]
            ej[0, i] = e
            ej[1, i] = 1.0 / (1.0 - hg * coef[2, i])
            a00 = 1.0 - hg * coef[0, i]
            a01 = -hg * coef[5, i]
            a10 = -hg * coef[6, i]
            a11 = 1.0 - hg * coef[1, i]
            rdet = 1.0 / (a00 * a11 - a01 * a10)
            ej[2, i] = a11 * rdet
            ej[3, i] = -a01 * rdet
            ej[4, i] = -a10 * rdet
            ej[5, i] = a00 * rdet
            cj[j] += hg * e * hg * (hg * coef[3, i] + coef[4, i]) * ej[1, i]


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
    n, h, m, J, damp_abs, delta_link = (
        p.chain.n,
        p.chain.h,
        p.chain.m,
        p.chain.J,
        p.terms.elasticity.damp_abs,
        p.terms.elasticity.delta_link,
    )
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
        dg = J[i]
        if damp_abs:
            dg += hg * delta_link[i] / h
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
    n, h, EI, damp_abs, delta_link, act = (
        p.chain.n,
        p.chain.h,
        p.terms.elasticity.EI,
        p.terms.elasticity.damp_abs,
        p.terms.elasticity.delta_link,
        p.terms.muscles.act,
    )
    nq = n + 2
    nu = ab.shape[0]
    nact = act.shape[0]
    nm = 2 * nact
    base = p.terms.muscles.off
    x[:] = 0.0
    hgh = hg / h
    for j in range(n - 1):
        mom = hgh * EI[j] * (b[3 + j] - b[2 + j]) + cj[j] * (b[nq + 3 + j] - b[nq + 2 + j])
        x[3 * j] += mom
        x[3 * j + 3] -= mom
    for k in range(nact):
        j = act[k]
        dq = b[3 + j] - b[2 + j]
        mom = 0.0
        for side in range(2):
            i = side * nact + k
            ucf = ej[4, i] * b[base + i] + ej[5, i] * b[base + nm + i]  # calcium pair first
            bp = b[base + 2 * nm + i] + hg * coef[7, i] * ucf
            mom += hg * ej[0, i] * (bp + hg * coef[3, i] * dq) * ej[1, i]
        x[3 * j] += mom
        x[3 * j + 3] -= mom
    if damp_abs:
        for i in range(n):
            x[3 * i] -= hgh * delta_link[i] * b[nq + 2 + i]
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
    u[nq] += x[1] / m0  # head link: m_1 a_1 = lambda_1 (S 10-11, S 14)
    u[nq + 1] += x[2] / m0
    for i in range(n):
        u[nq + 2 + i] += x[3 * i]
    for i in range(nq):
        u[i] = b[i] + hg * u[nq + i]
    for k in range(nact):
        j = act[k]
        dq = u[3 + j] - u[2 + j]
        dv = u[nq + 3 + j] - u[nq + 2 + j]
        for side in range(2):
            i = side * nact + k
            ip = base + 2 * nm + i
            bca, bcf = b[base + i], b[base + nm + i]
            u[base + i] = ej[2, i] * bca + ej[3, i] * bcf
            ucf = ej[4, i] * bca + ej[5, i] * bcf
            u[base + nm + i] = ucf
            bp = b[ip] + hg * coef[7, i] * ucf
            u[ip] = (bp + hg * (coef[3, i] * dq + coef[4, i] * dv)) * ej[1, i]
