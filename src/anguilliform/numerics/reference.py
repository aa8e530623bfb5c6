"""A plain numpy right-hand side, independent of the compiled kernels (for tests and benchmarks).

It uses the *dense Lagrange* form of the chain (spec §3): M(q) q'' = Q with
M = [[m_tot I, B], [B^T, G∘cos(phi_k − phi_l) + diag J]], solved with ``numpy.linalg.solve``, whereas
the compiled kernel uses the O(N) Newton–Euler joint-force recursion. Agreement of the two is a check
of both. Muscles, joints, drive and fluid are re-implemented with numpy array operations
(:data:`INDEPENDENT`); every other registered term (``model.rhs.REGISTRY``: the CPG, a new term)
is evaluated by its own law, its kernel's Python function (``kernel.py_func``) on a numpy
:class:`~anguilliform.model.term.Context`, so that the reference sees every term.
"""

from __future__ import annotations

import numpy as np

from ..model import rhs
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
from ..model.state import X1, Y1, mechanics_offsets
from ..model.swimmer import Swimmer
from ..model.term import (
    COS,
    DPSI,
    FX,
    FY,
    JT,
    KAPPA,
    M11,
    M22,
    OM,
    PHI,
    PSI,
    SIN,
    TAU,
    VX,
    VY,
    Context,
)

__all__ = ["INDEPENDENT", "reference_rhs"]

#: The terms this module writes again, independently of their kernels.
INDEPENDENT = frozenset({"taylor", "prescribed", "muscles", "elasticity", "reactive"})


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
    """The dense Lagrange right-hand side, one method per physical term of :data:`INDEPENDENT`,
    written independently; the other registered terms through their kernels (:meth:`_terms`)."""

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
        self.params = rhs.build_params(sw, self.stim.ravel())  # the registered terms' parameters

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        sw, n = self.sw, self.sw.n
        iphi, ivx1, ivy1, iom, end = mechanics_offsets(n)
        phi = y[iphi:ivx1]
        vx1, vy1 = y[ivx1], y[ivy1]
        om = y[iom:end]
        s, co = np.sin(phi), np.cos(phi)
        vx = vx1 - self.D @ (s * om)
        vy = vy1 + self.D @ (co * om)
        psi, dpsi = np.diff(phi), np.diff(om)
        dy = np.zeros_like(y)
        load, stim = self._terms(t, y, dy, phi, om, vx, vy)
        fx, fy = self._taylor(s, co, vx, vy)
        fx, fy = fx + load[FX], fy + load[FY]
        kappa = self._curvature(t, y, psi, dpsi, dy, stim) + load[KAPPA, : n - 1]
        tau = self._joint_torques(psi, dpsi, om, kappa) + load[TAU]
        M, Q = self._lagrange(phi, om, fx, fy, tau)
        if sw.reactive:
            M, Q = self._reactive(M, Q, phi, vx1, vy1, om)
        dy[X1], dy[Y1] = vx1, vy1
        dy[iphi:ivx1] = om
        dy[ivx1:end] = np.linalg.solve(M, Q)
        return dy

    def _terms(self, t, y, dy, phi, om, vx, vy):
        """The registered terms outside :data:`INDEPENDENT`, in registry order, by their kernels'
        Python functions on a numpy context of the state (their state rates into dy); returns the
        load rows they add (4, N) and the muscle stimulus after them (2, n_act). A term that
        changes the links' inertia (added mass) must be written here independently."""
        sw, n = self.sw, self.sw.n
        kin = np.zeros((8, n))
        kin[PHI], kin[OM], kin[SIN], kin[COS], kin[VX], kin[VY] = (
            phi, om, np.sin(phi), np.cos(phi), vx, vy,
        )  # fmt: skip
        kin[PSI, : n - 1], kin[DPSI, : n - 1] = np.diff(phi), np.diff(om)
        inertia = np.zeros((4, n))
        inertia[M11] = inertia[M22] = 1.0 / sw.mass
        inertia[JT] = sw.inertia
        bare = inertia.copy()
        ctx = Context(n, sw.h, kin, np.zeros((4, n)), inertia, self.stim.ravel().copy(), sw.mass)
        for term, params in zip(rhs.REGISTRY, self.params.terms, strict=True):
            if term.name not in INDEPENDENT:
                term.kernel.py_func(params, t, y, dy, ctx)
        if not np.array_equal(ctx.inertia, bare):
            raise NotImplementedError(
                "a term changes the links' inertia: write it in the reference"
            )
        return ctx.load, ctx.stim.reshape(2, self.nact)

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

    def _curvature(self, t, y, psi, dpsi, dy, stim):
        """Preferred curvature (1/m) of the drive: prescribed (spec §8) or muscles (S 37) under the
        stimulus stim (2, n_act); the muscles' rates go into dy."""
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
            p = self._muscles(y, psi, dpsi, dy, stim)
            kappa[sw.active] = sw.gain[1] * p[1] - sw.gain[0] * p[0]
        return kappa

    def _muscles(self, y, psi, dpsi, dy, stim):
        """Calcium and stress rates (S 22-35) into dy; returns the stresses (2, n_act) (Pa)."""
        sw, nact, h = self.sw, self.nact, self.sw.h
        par = sw.muscle.as_array()
        lay = sw.layout
        ca = y[lay.block("calcium_free")].reshape(2, nact)
        caf = y[lay.block("calcium_bound")].reshape(2, nact)
        p = y[lay.block("stress")].reshape(2, nact)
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
            stim > 0.5,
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
        dy[lay.block("calcium_free")] = dca.ravel()
        dy[lay.block("calcium_bound")] = -flux.ravel()
        dy[lay.block("stress")] = dp.ravel()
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
        iphi, nq = mechanics_offsets(n)[:2]  # q = (x1, y1, phi): its rates start at vx1
        M = np.zeros((nq, nq))
        M[X1, X1] = M[Y1, Y1] = m.sum()
        M[X1, iphi:] = M[iphi:, X1] = -s * self.u
        M[Y1, iphi:] = M[iphi:, Y1] = co * self.u
        M[iphi:, iphi:] = self.G * np.cos(phi[:, None] - phi[None, :]) + np.diag(sw.inertia)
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
        iphi = mechanics_offsets(n)[0]
        M[iphi:, iphi:] += np.diag(mu * h**2 / 12.0)
        Q = Q - A.T @ (mu * (Ad @ qd)) - Ad.T @ (mu * w) + dT
        vt = np.array([vx1 - Dt @ (s * om), vy1 + Dt @ (co * om)])  # tail force at s = l (R 7)
        tt = np.array([co[-1], s[-1]])
        nn = np.array([-s[-1], co[-1]])
        ut, wt = vt @ tt, vt @ nn
        F = self.sw.added_mass[-1] * (ut * wt * nn - 0.5 * wt**2 * tt)
        nq = mechanics_offsets(n)[1]
        jac = np.zeros((2, nq))  # d(x_tail, y_tail)/dq
        jac[0, X1] = jac[1, Y1] = 1.0
        jac[0, iphi:] = -Dt * s
        jac[1, iphi:] = Dt * co
        return M, Q + jac.T @ F
