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


def reference_rhs(sw: Swimmer, stim: np.ndarray) -> _Reference:
    """``fun(t, y)`` in plain numpy for the swimmer ``sw`` with a fixed stimulus (2 n_act,)."""
    return _Reference(sw, stim)


class _Reference:
    """The dense Lagrange right-hand side, one method per physical term (the terms of
    ``model.rhs.REGISTRY`` except the CPG, written independently)."""

    def __init__(self, sw: Swimmer, stim: np.ndarray) -> None:
        self.sw = sw
        n, h, m = sw.n, sw.h, sw.mass
        D = np.zeros((n, n))  # midpoint i = head midpoint + sum_k D[i, k] (cos, sin)(phi_k), (S 9)
        for i in range(1, n):
            D[i] = D[i - 1]
            D[i, i - 1] += h / 2
            D[i, i] += h / 2
        self.D = D
        self.G = D.T @ (m[:, None] * D)
        self.u = D.T @ m
        self.nact = sw.n_act
        self.stim = np.asarray(stim, float).reshape(2, self.nact) if self.nact else np.zeros((2, 0))
        self.mu = sw.added_mass * h  # (R 1): added mass of each link (kg)
        self.Dt = D[-1] + np.eye(n)[-1] * h / 2  # tail point: x_tail = x_1 + Dt cos(phi)

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        sw, n = self.sw, self.sw.n
        phi = y[2 : n + 2]
        vx1, vy1 = y[n + 2], y[n + 3]
        om = y[n + 4 : 2 * n + 4]
        s, co = np.sin(phi), np.cos(phi)
        vx = vx1 - self.D @ (s * om)
        vy = vy1 + self.D @ (co * om)
        fx, fy = self._taylor(s, co, vx, vy)
        psi, dpsi = np.diff(phi), np.diff(om)
        dy = np.empty_like(y)
        kappa = self._curvature(t, y, psi, dpsi, dy)
        tau = self._joint_torques(psi, dpsi, om, kappa)
        M, Q = self._lagrange(phi, om, fx, fy, tau)
        if sw.reactive:
            M, Q = self._reactive(M, Q, phi, vx1, vy1, om)
        dy[0], dy[1] = vx1, vy1
        dy[2 : n + 2] = om
        dy[n + 2 : 2 * n + 4] = np.linalg.solve(M, Q)
        return dy

    def _taylor(self, s, co, vx, vy):
        """Taylor's resistive force on each link, h W (N), (S 6-8)."""
        sw = self.sw
        if not sw.resistive:
            return np.zeros(sw.n), np.zeros(sw.n)
        f, a, h = sw.config.fluid, sw.config.body.semi_height, sw.h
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
        return -h * (-fn * s + ft * co), -h * (fn * co + ft * s)

    def _curvature(self, t, y, psi, dpsi, dy):
        """Preferred curvature (1/m) of the drive: prescribed (spec §8) or muscles (S 37); the
        muscles' rates go into dy."""
        sw = self.sw
        d, L = sw.config.drive, sw.config.body.length
        if d.kind == "prescribed":
            r = (
                1.0
                if d.ramp_time <= 0 or t >= d.ramp_time
                else 0.5 * (1 - np.cos(np.pi * t / d.ramp_time))
            )
            kw = 2 * np.pi / (d.wavelength * L)
            return d.offset + r * d.amplitude * np.sin(
                kw * sw.s_joint - 2 * np.pi * d.frequency * t
            )
        kappa = np.zeros(sw.n - 1)
        if self.nact:
            p = self._muscles(y, psi, dpsi, dy)
            kappa[sw.active] = sw.gain[1] * p[1] - sw.gain[0] * p[0]
        return kappa

    def _muscles(self, y, psi, dpsi, dy):
        """Calcium and stress rates (S 22-35) into dy; returns the stresses (2, n_act) (Pa)."""
        sw, nact, h = self.sw, self.nact, self.sw.h
        par = sw.muscle.as_array()
        base = 2 * sw.n + 4
        ca = y[base : base + 2 * nact].reshape(2, nact)
        caf = y[base + 2 * nact : base + 4 * nact].reshape(2, nact)
        p = y[base + 4 * nact :].reshape(2, nact)
        w = sw.arm
        ps, dps = psi[sw.active], dpsi[sw.active]
        ch, sh = np.cos(ps / 2), np.sin(ps / 2)
        lr, ll = h * ch - 2 * w * sh, h * ch + 2 * w * sh  # (S 36)
        vr, vl = (-h / 2 * sh - w * ch) * dps, (-h / 2 * sh + w * ch) * dps
        L0, sc = sw.muscle.L0, sw.config.muscle.strain_scale
        L = np.vstack([L0 + sc * L0 * (ll / h - 1), L0 + sc * L0 * (lr / h - 1)])
        V = np.vstack([sc * L0 * vl / h, sc * L0 * vr / h])
        flux = (par[_I_K4] * caf - par[_I_K3] * ca) * (1 - caf)
        dca = flux + np.where(
            self.stim > 0.5,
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
        return p

    def _joint_torques(self, psi, dpsi, om, kappa):
        """Torques on the link angles of the viscoelastic joints (N m), (S 12-14), (S 21)."""
        sw, h = self.sw, self.sw.h
        if sw.config.body.damping_target == "joint":
            mom = sw.EI * (psi / h - kappa) + sw.delta * dpsi / h
            return np.concatenate([mom, [0.0]]) - np.concatenate([[0.0], mom])
        mom = sw.EI * (psi / h - kappa)
        return np.concatenate([mom, [0.0]]) - np.concatenate([[0.0], mom]) - sw.delta_link * om / h

    def _lagrange(self, phi, om, fx, fy, tau):
        """Mass matrix M(q) and generalised force Q of the chain in q = (x1, y1, phi), spec §3."""
        sw, D, n = self.sw, self.D, self.sw.n
        m = sw.mass
        s, co = np.sin(phi), np.cos(phi)
        axv = -D @ (co * om**2)  # velocity-squared accelerations of the midpoints
        ayv = -D @ (s * om**2)
        gx, gy = fx - m * axv, fy - m * ayv
        M = np.zeros((n + 2, n + 2))
        M[0, 0] = M[1, 1] = m.sum()
        M[0, 2:] = M[2:, 0] = -s * self.u
        M[1, 2:] = M[2:, 1] = co * self.u
        M[2:, 2:] = self.G * np.cos(phi[:, None] - phi[None, :]) + np.diag(sw.inertia)
        Q = np.concatenate([[gx.sum(), gy.sum()], tau - s * (D.T @ gx) + co * (D.T @ gy)])
        return M, Q

    def _reactive(self, M, Q, phi, vx1, vy1, om):
        """Dense Lagrange form of (R 3): T_w = sum mu_i w_i^2 / 2 + Ja_i omega_i^2 / 2, w = A(phi) q',
        A = [-sin phi, cos phi, D o cos(phi_i - phi_k)]; generalised force
        -(d/dt dT_w/dq' - dT_w/dq) = -A^T mu A q'' - A^T mu A' q' - A'^T mu w + dT_w/dq,
        plus the tail force (R 7) through the Jacobian of the tail point."""
        D, mu, Dt, n, h = self.D, self.mu, self.Dt, self.sw.n, self.sw.h
        s, co = np.sin(phi), np.cos(phi)
        dphi = phi[:, None] - phi[None, :]
        qd = np.concatenate([[vx1, vy1], om])
        A = np.column_stack([-s, co, D * np.cos(dphi)])
        Ad = np.column_stack([-co * om, -s * om, -D * np.sin(dphi) * (om[:, None] - om[None, :])])
        w = A @ qd
        dw = D * np.sin(dphi) * om[None, :]  # dw_i/dphi_j
        dw[np.diag_indices(n)] += -co * vx1 - s * vy1 - (D * np.sin(dphi)) @ om
        dT = np.concatenate([[0.0, 0.0], dw.T @ (mu * w)])
        M = M + A.T @ (mu[:, None] * A)
        M[2:, 2:] += np.diag(mu * h**2 / 12.0)
        Q = Q - A.T @ (mu * (Ad @ qd)) - Ad.T @ (mu * w) + dT
        vt = np.array([vx1 - Dt @ (s * om), vy1 + Dt @ (co * om)])  # tail force at s = l (R 7)
        tt = np.array([co[-1], s[-1]])
        nn = np.array([-s[-1], co[-1]])
        ut, wt = vt @ tt, vt @ nn
        F = self.sw.added_mass[-1] * (ut * wt * nn - 0.5 * wt**2 * tt)
        jac = np.zeros((2, n + 2))
        jac[0, 0] = jac[1, 1] = 1.0
        jac[0, 2:] = -Dt * s
        jac[1, 2:] = Dt * co
        return M, Q + jac.T @ F
