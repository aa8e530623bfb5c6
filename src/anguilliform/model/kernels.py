"""Compiled right-hand side of the swimmer (spec §3, §4, §5, §8, §8b).

State layout (length 2N + 4 + 6 n_act), see :func:`anguilliform.simulate.state_labels`::

    y = [x1, y1, phi_1..phi_N, vx1, vy1, omega_1..omega_N,
         Ca (2, n_act), Caf (2, n_act), P (2, n_act)]   # muscle blocks row 0 = left, row 1 = right

CPG drive: followed by the oscillator phases theta (n_act) and the filtered strains sigma (n_act).

Reduced coordinates q = (x1, y1, phi) (spec §3 "Resolved (method)"): midpoints follow from (S 9) by
x_{i+1} = x_i + (h/2)(cos phi_i + cos phi_{i+1}), so inextensibility holds to rounding. The
accelerations come from the Newton–Euler equations (S 10–14): the joint forces solve a
block-tridiagonal (2×2) SPD system, in O(N) (:func:`_chain_accelerations`). The dense Lagrange form
of the same equations is the numpy reference path (``anguilliform.numerics.reference``).

Fluid: Taylor's resistive forces (spec §8b, :func:`taylor_forces`) and/or Lighthill's reactive
forces (docs/model.md (R 1-9)): the added mass enters the links' 2x2 masses
(:func:`added_mass_blocks`), its velocity, Munk and tail terms the applied forces
(:func:`reactive_forces`).
"""

from __future__ import annotations

import inspect

import numpy as np
from numba import njit

from .muscle import _muscle_point

DRIVE_NONE, DRIVE_PRESCRIBED, DRIVE_MUSCLE, DRIVE_CPG = 0, 1, 2, 3
# layout of the CPG parameter array (docs/cpg.md)
(
    _C_OMEGA,
    _C_ADESC,
    _C_AASC,
    _C_BIAS,
    _C_GAIN,
    _C_TAU,
    _C_DUTY,
    _C_FAMP,
    _C_FOMEGA,
    _C_FREG,
    _C_FK,
) = range(11)


@njit(cache=True)
def taylor_forces(vx, vy, phi, h, rho_f, a, cn, ct, mu, tlaw, fx, fy):
    """Force on each link, h W (N), from Taylor's law (spec §8b, (S 6–8)); written into fx, fy."""
    sq8 = np.sqrt(8.0 * rho_f * a * mu)
    sq2 = ct * np.sqrt(2.0 * rho_f * a * mu)
    for i in range(phi.shape[0]):
        c = np.cos(phi[i])
        s = np.sin(phi[i])
        vn = -s * vx[i] + c * vy[i]  # v . n, n = (-sin, cos)
        vt = c * vx[i] + s * vy[i]  # v . t
        avn = abs(vn)
        fn = rho_f * a * cn * avn * vn + sq8 * np.sqrt(avn) * vn
        if tlaw == 0:
            ft = sq2 * np.sqrt(avn) * vt
        else:
            ft = sq2 * np.sqrt(abs(vt)) * vt
        # W = -F_N n - F_T t, force on link = h W
        fx[i] = -h * (fn * (-s) + ft * c)
        fy[i] = -h * (fn * c + ft * s)


@njit(cache=True)
def prescribed_curvature(t, K, kwave, omega, ramp, offset, s_joint):
    """Preferred curvature of spec §8 at joints (1/m): offset + r(t) K sin(k s − ω t)."""
    r = 1.0
    if ramp > 0.0 and t < ramp:
        r = 0.5 * (1.0 - np.cos(np.pi * t / ramp))
    out = np.empty(s_joint.shape[0])
    for j in range(s_joint.shape[0]):
        out[j] = offset + r * K * np.sin(kwave * s_joint[j] - omega * t)
    return out


@njit(cache=True, error_model="numpy")
def _chain_accelerations(n, h, m, m11, m12, m22, J, s, c, om, fx, fy, tau, dy):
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


@njit(cache=True)
def reactive_forces(vx, vy, om, s, c, h, ma, fx, fy, tau):
    """Lighthill's reactive forces on the links (docs/model.md (R 4)-(R 7)), added into fx, fy, tau.

    ma (N,) is the lateral added mass per unit length m_a (kg/m). Per link, with u = v.t, w = v.n and
    mu = m_a h, the velocity part of -d/dt(mu w n) (the acceleration part, -mu n n^T a, is inertia
    and sits in the mass matrix) and the Munk moment of the convected slice momentum:
        F_i += mu omega (u n + w t),   tau_i += -mu u w                        (R 5)
    and at the tail end s = l, where the slice momentum is shed into the wake (Lighthill 1971):
        F_tail = m_a (u w n - w^2 t / 2),  w = w_N + (h/2) omega_N, arm (h/2) t_N   (R 7)
    """
    n = om.shape[0]
    for i in range(n):
        u = c[i] * vx[i] + s[i] * vy[i]
        w = -s[i] * vx[i] + c[i] * vy[i]
        mu = ma[i] * h
        fx[i] += mu * om[i] * (-u * s[i] + w * c[i])
        fy[i] += mu * om[i] * (u * c[i] + w * s[i])
        tau[i] -= mu * u * w
    k = n - 1
    ut = c[k] * vx[k] + s[k] * vy[k]
    wt = -s[k] * vx[k] + c[k] * vy[k] + 0.5 * h * om[k]
    fn = ma[k] * ut * wt
    ft = -0.5 * ma[k] * wt * wt
    fx[k] += -fn * s[k] + ft * c[k]
    fy[k] += fn * c[k] + ft * s[k]
    tau[k] += 0.5 * h * fn  # (h/2) t x F_tail


@njit(cache=True)
def added_mass_blocks(m, J, s, c, h, ma):
    """Inverse translational masses (m11, m12, m22) and rotary inertias of the links, (R 6).

    (m I + mu n n^T)^-1 = I/m - beta n n^T with beta = mu / (m (m + mu)), mu = m_a h;
    J + m_a h^3 / 12 (the slice's lateral velocity varies linearly along the rigid link).
    """
    n = m.shape[0]
    m11 = np.empty(n)
    m12 = np.empty(n)
    m22 = np.empty(n)
    Jt = np.empty(n)
    for i in range(n):
        mu = ma[i] * h
        beta = mu / (m[i] * (m[i] + mu))
        m11[i] = 1.0 / m[i] - beta * s[i] * s[i]
        m12[i] = beta * s[i] * c[i]
        m22[i] = 1.0 / m[i] - beta * c[i] * c[i]
        Jt[i] = J[i] + mu * h * h / 12.0
    return m11, m12, m22, Jt


@njit(cache=True, error_model="numpy")
def _cpg(t, y, dy, off, nact, act, psi, h, w, cpar):
    """Phase-oscillator chain (docs/cpg.md); writes d(theta)/dt and d(sigma)/dt, returns the stimulus.

    theta_k' = 2 pi f + a_d sin(theta_{k-1} - theta_k - phi) + a_a sin(theta_{k+1} - theta_k + phi)
               - g sigma_k sin(theta_k),
    with sigma_k the left-side strain (S 36) at joint k, low-pass filtered with time constant tau
    (the sensory delay; tau = 0: instantaneous). Left on while theta_k >= 0 and
    frac(theta_k / 2 pi) < duty; right half a cycle later (spec §6 with theta for 2 pi (f t - s/lambda)).
    """
    stim = np.empty(2 * nact)
    for k in range(nact):
        th = y[off + k]
        sig = y[off + nact + k]
        j = act[k]
        strain = (h * np.cos(0.5 * psi[j]) + 2.0 * w[k] * np.sin(0.5 * psi[j])) / h - 1.0
        if cpar[_C_TAU] > 0.0:
            dy[off + nact + k] = (strain - sig) / cpar[_C_TAU]
        else:
            dy[off + nact + k] = 0.0
            sig = strain
        rate = cpar[_C_OMEGA] - cpar[_C_GAIN] * sig * np.sin(th)
        if k > 0:
            rate += cpar[_C_ADESC] * np.sin(y[off + k - 1] - th - cpar[_C_BIAS])
        if k < nact - 1:
            rate += cpar[_C_AASC] * np.sin(y[off + k + 1] - th + cpar[_C_BIAS])
        dy[off + k] = rate
        cyc = th / (2.0 * np.pi)
        d = cpar[_C_DUTY]
        stim[k] = 1.0 if (cyc >= 0.0 and cyc - np.floor(cyc) < d) else 0.0
        cr = cyc - 0.5
        stim[nact + k] = 1.0 if (cr >= 0.0 and cr - np.floor(cr) < d) else 0.0
    return stim


@njit(cache=True, error_model="numpy")
def rhs_kernel(
    t, y, n, h, m, J, EI, delta, damp_abs, delta_link,
    fluid_on, rho_f, a, cn, ct, mu, tlaw, reactive, ma,
    drive, K, kwave, omega, ramp, offset, s_joint,
    act, stim, mpar, gain, w, L0, scale, cpar,
):  # fmt: skip
    """dy/dt for the whole swimmer (spec §3–§8b); see the module docstring for the layout."""
    dy = np.empty_like(y)
    phi = y[2 : 2 + n]
    vx1 = y[n + 2]
    vy1 = y[n + 3]
    om = y[n + 4 : 2 * n + 4]
    s = np.sin(phi)
    c = np.cos(phi)

    # midpoint velocities and velocity-squared accelerations from (S 9)
    vx = np.empty(n)
    vy = np.empty(n)
    vx[0] = vx1
    vy[0] = vy1
    for i in range(n - 1):  # (S 9) differentiated once
        vx[i + 1] = vx[i] - 0.5 * h * (s[i] * om[i] + s[i + 1] * om[i + 1])
        vy[i + 1] = vy[i] + 0.5 * h * (c[i] * om[i] + c[i + 1] * om[i + 1])

    fx = np.zeros(n)
    fy = np.zeros(n)
    if fluid_on:
        taylor_forces(vx, vy, phi, h, rho_f, a, cn, ct, mu, tlaw, fx, fy)

    # joint strain, preferred curvature (spec §4, §8, (S 37)) and muscles (spec §5)
    nj = n - 1
    psi = phi[1:] - phi[:-1]
    dpsi = om[1:] - om[:-1]
    kappa = np.zeros(nj)
    nact = act.shape[0]
    base = 2 * n + 4
    if drive == DRIVE_PRESCRIBED:
        kappa = prescribed_curvature(t, K, kwave, omega, ramp, offset, s_joint)
    elif (drive == DRIVE_MUSCLE or drive == DRIVE_CPG) and nact > 0:
        nm = 2 * nact
        if drive == DRIVE_CPG:
            stim = _cpg(t, y, dy, base + 3 * nm, nact, act, psi, h, w, cpar)
            if cpar[_C_FAMP] != 0.0:  # tail bent sinusoidally (entrainment experiment)
                for j in range(nj):
                    if s_joint[j] >= cpar[_C_FREG]:
                        kappa[j] += cpar[_C_FAMP] * np.sin(
                            cpar[_C_FOMEGA] * t - cpar[_C_FK] * s_joint[j]
                        )
        for k in range(nact):
            j = act[k]
            # (S 36) mapped onto the preparation (spec §5)
            ch = np.cos(0.5 * psi[j])
            sh = np.sin(0.5 * psi[j])
            lr = h * ch - 2.0 * w[k] * sh
            ll = h * ch + 2.0 * w[k] * sh
            vr = (-0.5 * h * sh - w[k] * ch) * dpsi[j]
            vl = (-0.5 * h * sh + w[k] * ch) * dpsi[j]
            for side in range(2):
                if side == 0:
                    Lx = L0 + scale * L0 * (ll / h - 1.0)
                    Vx = scale * L0 * vl / h
                else:
                    Lx = L0 + scale * L0 * (lr / h - 1.0)
                    Vx = scale * L0 * vr / h
                i = side * nact + k
                d0, d1, d2 = _muscle_point(
                    y[base + i], y[base + nm + i], y[base + 2 * nm + i], Lx, Vx, stim[i], mpar
                )
                dy[base + i] = d0
                dy[base + nm + i] = d1
                dy[base + 2 * nm + i] = d2
        for k in range(nact):
            # (S 37), spec §7: kappa = gain_R P_R - gain_L P_L
            kappa[act[k]] += (
                gain[1, k] * y[base + 2 * nm + nact + k] - gain[0, k] * y[base + 2 * nm + k]
            )

    # generalised force on each link angle: tau_k = M_k - M_{k-1} (S 12), M_0 = M_N = 0 (S 14)
    tau = np.zeros(n)
    for j in range(nj):
        mom = EI[j] * (psi[j] / h - kappa[j])
        if not damp_abs:
            mom += delta[j] * dpsi[j] / h  # (S 13), (S 21)
        tau[j] += mom
        tau[j + 1] -= mom
    if damp_abs:
        for i in range(n):
            tau[i] -= delta_link[i] * om[i] / h

    # O(N) Newton-Euler solve (S 10-14): joint forces lam_k = (f_k, g_k), k = 0..N-2, from the
    # block-tridiagonal SPD system a_k^+ = a_{k+1}^- (the two links' accelerations at joint k)
    if reactive:  # Lighthill's added mass: inertia (R 6) plus velocity and tail terms (R 5, R 7)
        reactive_forces(vx, vy, om, s, c, h, ma, fx, fy, tau)
        m11, m12, m22, Jt = added_mass_blocks(m, J, s, c, h, ma)
        _chain_accelerations(n, h, m, m11, m12, m22, Jt, s, c, om, fx, fy, tau, dy)
    else:
        im = 1.0 / m
        _chain_accelerations(n, h, m, im, np.zeros(n), im, J, s, c, om, fx, fy, tau, dy)
    dy[0] = vx1
    dy[1] = vy1
    dy[2 : n + 2] = om
    return dy


#: Names of ``rhs_kernel``'s parameters after (t, y), in order: the layout of ``Swimmer.kernel_args``.
KERNEL_ARGS: tuple[str, ...] = tuple(inspect.signature(rhs_kernel.py_func).parameters)[2:]
