"""A plain numpy right-hand side, independent of the compiled kernels (for tests and benchmarks).

It uses the *dense Lagrange* form of the chain (spec §3): M(q) q'' = Q with
M = [[m_tot I, B], [B^T, G∘cos(phi_k − phi_l) + diag J]], solved with ``numpy.linalg.solve``, whereas
the compiled kernel uses the O(N) Newton–Euler joint-force recursion. Agreement of the two is a check
of both. Muscles and fluid are re-implemented with numpy array operations.
"""

from __future__ import annotations

import numpy as np

from ..model.muscle import (
    _I_ALN,
    _I_ALPC,
    _I_AMAX,
    _I_ASH,
    _I_C,
    _I_K1,
    _I_K2,
    _I_K3,
    _I_K4,
    _I_K5,
    _I_LAM2,
    _I_LAMC,
    _I_LC0,
    _I_LS0,
    _I_MU,
    _I_P0,
    _I_S,
)
from ..model.swimmer import Swimmer

__all__ = ["reference_rhs"]


def _pdot(A, kP, V, mu, a_sh, a_ln, a_max):
    """Vectorised exact solution of (S 35) (same branches as muscle.solve_pdot)."""
    x0 = mu * V
    length = x0 - A + kP >= 0
    xb = mu * (V - (a_max - 1) / a_ln)
    clamp_hi = xb - A * a_max + kP >= 0
    xa = mu * (V + 1 / a_sh)
    clamp_lo = xa + kP <= 0
    lengthening = (A * (1 + a_ln * V) - kP) / (1 + A * a_ln / mu)
    shortening = (A * (1 + a_sh * V) - kP) / (1 + A * a_sh / mu)
    return np.where(
        length, np.where(clamp_hi, A * a_max - kP, lengthening), np.where(clamp_lo, -kP, shortening)
    )


def reference_rhs(sw: Swimmer, stim: np.ndarray):
    """``fun(t, y)`` in plain numpy for the swimmer ``sw`` with a fixed stimulus (2 n_act,)."""
    c = sw.config
    n, h = sw.n, sw.h
    m, J = sw.mass, sw.inertia
    D = np.zeros((n, n))
    for i in range(1, n):
        D[i] = D[i - 1]
        D[i, i - 1] += h / 2
        D[i, i] += h / 2
    G = D.T @ (m[:, None] * D)
    u = D.T @ m
    mtot = m.sum()
    f = c.fluid
    a = c.body.semi_height
    par = sw.muscle.as_array()
    act = sw.active
    nact = sw.n_act
    stim = np.asarray(stim, float).reshape(2, nact) if nact else np.zeros((2, 0))
    d = c.drive
    kw = 2 * np.pi / (d.wavelength * c.body.length)

    mu = sw.added_mass * h  # (R 1): added mass of each link (kg)
    Ja = mu * h**2 / 12.0
    Dt = D[-1] + np.eye(n)[-1] * h / 2  # tail point: x_tail = x_1 + Dt cos(phi)
    ma_tail = sw.added_mass[-1]

    def _reactive_lagrange(M, Q, phi, vx1, vy1, om):
        """Dense Lagrange form of (R 3): T_w = sum mu_i w_i^2 / 2 + Ja_i omega_i^2 / 2, w = A(phi) q',
        A = [-sin phi, cos phi, D o cos(phi_i - phi_k)]; generalised force
        -(d/dt dT_w/dq' - dT_w/dq) = -A^T mu A q'' - A^T mu A' q' - A'^T mu w + dT_w/dq,
        plus the tail force (R 7) through the Jacobian of the tail point."""
        s, co = np.sin(phi), np.cos(phi)
        dphi = phi[:, None] - phi[None, :]
        qd = np.concatenate([[vx1, vy1], om])
        A = np.column_stack([-s, co, D * np.cos(dphi)])
        Ad = np.column_stack([-co * om, -s * om, -D * np.sin(dphi) * (om[:, None] - om[None, :])])
        w = A @ qd
        # dw_i/dphi_j
        dw = D * np.sin(dphi) * om[None, :]
        dw[np.diag_indices(n)] += -co * vx1 - s * vy1 - (D * np.sin(dphi)) @ om
        dT = np.concatenate([[0.0, 0.0], dw.T @ (mu * w)])
        M = M + A.T @ (mu[:, None] * A)
        M[2:, 2:] += np.diag(Ja)
        Q = Q - A.T @ (mu * (Ad @ qd)) - Ad.T @ (mu * w) + dT
        # tail force at s = l (R 7)
        vt = np.array([vx1 - Dt @ (s * om), vy1 + Dt @ (co * om)])
        tt = np.array([co[-1], s[-1]])
        nn = np.array([-s[-1], co[-1]])
        ut, wt = vt @ tt, vt @ nn
        F = ma_tail * (ut * wt * nn - 0.5 * wt**2 * tt)
        jac = np.zeros((2, n + 2))
        jac[0, 0] = jac[1, 1] = 1.0
        jac[0, 2:] = -Dt * s
        jac[1, 2:] = Dt * co
        return M, Q + jac.T @ F

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        phi = y[2 : n + 2]
        vx1, vy1 = y[n + 2], y[n + 3]
        om = y[n + 4 : 2 * n + 4]
        s, co = np.sin(phi), np.cos(phi)
        vx = vx1 - D @ (s * om)
        vy = vy1 + D @ (co * om)
        axv = -D @ (co * om**2)
        ayv = -D @ (s * om**2)
        fx = np.zeros(n)
        fy = np.zeros(n)
        if sw.resistive:
            vn = -s * vx + co * vy
            vt = co * vx + s * vy
            fn = (
                f.density * a * f.normal_coefficient * abs(vn) * vn
                + np.sqrt(8 * f.density * a * f.viscosity) * np.sqrt(abs(vn)) * vn
            )
            speed = abs(vn) if f.tangential_law == "normal_velocity" else abs(vt)
            ft = (
                f.tangential_coefficient
                * np.sqrt(2 * f.density * a * f.viscosity)
                * np.sqrt(speed)
                * vt
            )
            fx = -h * (-fn * s + ft * co)
            fy = -h * (fn * co + ft * s)
        psi = np.diff(phi)
        dpsi = np.diff(om)
        kappa = np.zeros(n - 1)
        dy = np.empty_like(y)
        if d.kind == "prescribed":
            r = (
                1.0
                if d.ramp_time <= 0 or t >= d.ramp_time
                else 0.5 * (1 - np.cos(np.pi * t / d.ramp_time))
            )
            kappa = d.offset + r * d.amplitude * np.sin(
                kw * sw.s_joint - 2 * np.pi * d.frequency * t
            )
        elif nact:
            base = 2 * n + 4
            ca = y[base : base + 2 * nact].reshape(2, nact)
            caf = y[base + 2 * nact : base + 4 * nact].reshape(2, nact)
            p = y[base + 4 * nact :].reshape(2, nact)
            w = sw.arm
            ps, dps = psi[act], dpsi[act]
            ch, sh = np.cos(ps / 2), np.sin(ps / 2)
            lr, ll = h * ch - 2 * w * sh, h * ch + 2 * w * sh
            vr, vl = (-h / 2 * sh - w * ch) * dps, (-h / 2 * sh + w * ch) * dps
            L0, sc = sw.muscle.L0, c.muscle.strain_scale
            L = np.vstack([L0 + sc * L0 * (ll / h - 1), L0 + sc * L0 * (lr / h - 1)])
            V = np.vstack([sc * L0 * vl / h, sc * L0 * vr / h])
            flux = (par[_I_K4] * caf - par[_I_K3] * ca) * (1 - caf)
            on = stim > 0.5
            dca = flux + np.where(
                on,
                par[_I_K1] * (par[_I_C] - ca - caf),
                par[_I_K2] * ca * (par[_I_C] - par[_I_S] - ca - caf),
            )
            if par[_I_LAMC] < 0:
                lc = L - par[_I_LS0] - p / par[_I_MU]
                lam = np.clip(1 + par[_I_LAM2] * (lc - par[_I_LC0]) ** 2, 0, 1)
            else:
                lam = par[_I_LAMC]
            A = par[_I_K5] * par[_I_P0] * lam * caf
            if par[_I_ALPC] < 0:
                dp = _pdot(A, par[_I_K5] * p, V, par[_I_MU], par[_I_ASH], par[_I_ALN], par[_I_AMAX])
            else:
                dp = A * par[_I_ALPC] - par[_I_K5] * p
            dy[base:] = np.concatenate([dca.ravel(), -flux.ravel(), dp.ravel()])
            kappa[act] = sw.gain[1] * p[1] - sw.gain[0] * p[0]
        if c.body.damping_target == "joint":
            mom = sw.EI * (psi / h - kappa) + sw.delta * dpsi / h
            tau = np.concatenate([mom, [0.0]]) - np.concatenate([[0.0], mom])
        else:
            mom = sw.EI * (psi / h - kappa)
            tau = (
                np.concatenate([mom, [0.0]]) - np.concatenate([[0.0], mom]) - sw.delta_link * om / h
            )
        gx, gy = fx - m * axv, fy - m * ayv
        M = np.zeros((n + 2, n + 2))
        M[0, 0] = M[1, 1] = mtot
        M[0, 2:] = M[2:, 0] = -s * u
        M[1, 2:] = M[2:, 1] = co * u
        M[2:, 2:] = G * np.cos(phi[:, None] - phi[None, :]) + np.diag(J)
        Q = np.concatenate([[gx.sum(), gy.sum()], tau - s * (D.T @ gx) + co * (D.T @ gy)])
        if sw.reactive:
            M, Q = _reactive_lagrange(M, Q, phi, vx1, vy1, om)
        acc = np.linalg.solve(M, Q)
        dy[0], dy[1] = vx1, vy1
        dy[2 : n + 2] = om
        dy[n + 2 : 2 * n + 4] = acc
        return dy

    return fun
