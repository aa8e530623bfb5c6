"""The water: Taylor's resistive forces (spec §8b, (S 6-8)) and Lighthill's reactive (added-mass)
forces (docs/model.md (R 1-9)), each a force term of the right-hand side (:mod:`.term`).

The reactive term runs last: its added mass enters the links' 2x2 masses (:func:`added_mass_blocks`),
its velocity, Munk and tail terms the applied forces (:func:`reactive_forces`). It sets the inertia
rows from the bare masses: it is the one term that changes the inertia (a second one would have to
add its added mass before the 2x2 blocks are inverted).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from .chain import midpoint_kinematics
from .term import COS, FX, FY, JT, M11, M12, M22, OM, SIN, TAU, VX, VY, Samples, Term, f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = [
    "REACTIVE",
    "TAYLOR",
    "ReactiveParams",
    "TaylorParams",
    "added_mass_blocks",
    "reactive_forces",
    "taylor_forces",
]


class TaylorParams(NamedTuple):
    """Taylor's resistive law (spec §8b)."""

    on: bool  # fluid.enabled and fluid.model in ('resistive', 'combined')
    rho_f: float  # fluid density (kg/m^3)
    a: float  # semi-height of the section (m)
    cn: float  # normal drag coefficient C_N (-)
    ct: float  # tangential drag coefficient C_T (-)
    mu: float  # dynamic viscosity (Pa s)
    tlaw: int  # 0: tangential force from the normal velocity (as printed), 1: from the tangential


def build_taylor(sw: Swimmer) -> TaylorParams:
    c = sw.config
    f = c.fluid
    return TaylorParams(
        bool(sw.resistive),
        float(f.density),
        float(c.body.semi_height),
        float(f.normal_coefficient),
        float(f.tangential_coefficient),
        float(f.viscosity),
        0 if f.tangential_law == "normal_velocity" else 1,
    )


@njit(cache=True, error_model="numpy")
def taylor_forces(vx, vy, sin_phi, cos_phi, h, rho_f, a, cn, ct, mu, tlaw, fx, fy):
    """Force on each link, h W (N), from Taylor's law (spec §8b, (S 6–8)); added into fx, fy.

    vx, vy (N,) midpoint velocities (m/s); sin_phi, cos_phi (N,) of the link angles."""
    sq8 = np.sqrt(8.0 * rho_f * a * mu)
    sq2 = ct * np.sqrt(2.0 * rho_f * a * mu)
    for i in range(sin_phi.shape[0]):
        c = cos_phi[i]
        s = sin_phi[i]
        vn = -s * vx[i] + c * vy[i]  # v . n, n = (-sin, cos)
        vt = c * vx[i] + s * vy[i]  # v . t
        avn = abs(vn)
        fn = rho_f * a * cn * avn * vn + sq8 * np.sqrt(avn) * vn
        if tlaw == 0:
            ft = sq2 * np.sqrt(avn) * vt
        else:
            ft = sq2 * np.sqrt(abs(vt)) * vt
        # W = -F_N n - F_T t, force on link = h W
        fx[i] += -h * (fn * (-s) + ft * c)
        fy[i] += -h * (fn * c + ft * s)


@njit(cache=True, error_model="numpy", inline="always")
def taylor_term(p, t, y, dy, ctx):
    """Add Taylor's forces on the links into the context's FX, FY rows."""
    if p.on:
        kin, load = ctx.kin, ctx.load
        taylor_forces(
            kin[VX],
            kin[VY],
            kin[SIN],
            kin[COS],
            ctx.h,
            p.rho_f,
            p.a,
            p.cn,
            p.ct,
            p.mu,
            p.tlaw,
            load[FX],
            load[FY],
        )


def taylor_budget(sw: Swimmer, samples: Samples) -> dict[str, np.ndarray]:
    """``resistive_force`` (2, n_t), the summed Taylor force (N), and ``resistive_power`` (n_t,),
    sum_i h W_i . v_i (W, <= 0): the kernel's :func:`taylor_forces` at every sample."""
    vx, vy, phi = samples.vx, samples.vy, samples.phi
    nt, n = phi.shape
    fres = np.zeros((2, nt))
    pres = np.zeros(nt)
    if sw.resistive:
        p = build_taylor(sw)
        fx, fy = np.empty(n), np.empty(n)
        sin_phi, cos_phi = np.sin(phi), np.cos(phi)
        for k in range(nt):
            fx[:] = 0.0  # taylor_forces adds into them
            fy[:] = 0.0
            taylor_forces(vx[k], vy[k], sin_phi[k], cos_phi[k], sw.h, p.rho_f, p.a, p.cn, p.ct,
                          p.mu, p.tlaw, fx, fy)  # fmt: skip
            fres[:, k] = fx.sum(), fy.sum()
            pres[k] = fx @ vx[k] + fy @ vy[k]
    return {"resistive_force": fres, "resistive_power": pres}


TAYLOR = Term("taylor", TaylorParams, taylor_term, build_taylor, budget=taylor_budget)


class ReactiveParams(NamedTuple):
    """Lighthill's reactive fluid (docs/model.md (R 1-7))."""

    on: bool  # fluid.enabled and fluid.model in ('reactive', 'combined')
    ma: np.ndarray  # (N,) lateral added mass per unit length m_a (kg/m), (R 1)


def build_reactive(sw: Swimmer) -> ReactiveParams:
    return ReactiveParams(bool(sw.reactive), f64(sw.added_mass))


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy", inline="always")
def reactive_term(p, t, y, dy, ctx):
    """Add the reactive forces and torques, and the added mass into the links' inertia (R 5-7)."""
    if p.on:
        kin, load, inertia, h = ctx.kin, ctx.load, ctx.inertia, ctx.h
        reactive_forces(
            kin[VX], kin[VY], kin[OM], kin[SIN], kin[COS], h, p.ma, load[FX], load[FY], load[TAU]
        )
        m11, m12, m22, Jt = added_mass_blocks(ctx.mass, inertia[JT], kin[SIN], kin[COS], h, p.ma)
        for i in range(ctx.n):
            inertia[M11, i] = m11[i]
            inertia[M12, i] = m12[i]
            inertia[M22, i] = m22[i]
            inertia[JT, i] = Jt[i]


def reactive_budget(sw: Swimmer, samples: Samples) -> dict[str, np.ndarray]:
    """The water's entries of the budgets (R 2), (R 7), (R 8-9), numpy over the samples (links
    first): ``water_momentum`` sum_i m_a h w_i n_i (2, n_t) (kg m/s), ``water_energy``
    sum_i (m_a h w_i^2 + m_a h^3 omega_i^2 / 12) / 2 (J), and Lighthill's tail term ``tail_force``
    F_tail (2, n_t) (N), ``tail_power`` F_tail . v_tail = m_a u w^2 / 2 (W; with u = v.t < 0 when
    the tail moves head first, minus the kinetic energy shed into the wake per unit time), and its
    velocities ``tail_tangential_velocity`` u and ``tail_normal_velocity`` w (m/s)."""
    st, h = samples.state, sw.h
    phi, om = st["phi"], st["omega"]  # (N, n_t)
    _, _, vx, vy = midpoint_kinematics(st["x1"], st["y1"], st["vx1"], st["vy1"], phi, om, h)
    s, c = np.sin(phi), np.cos(phi)
    mu = (sw.added_mass * h)[:, None]
    w = -s * vx + c * vy
    momentum = np.array([np.sum(-mu * w * s, axis=0), np.sum(mu * w * c, axis=0)])
    energy = 0.5 * np.sum(mu * (w**2 + h**2 * om**2 / 12.0), axis=0)
    st_, ct_ = s[-1], c[-1]
    u = ct_ * vx[-1] + st_ * vy[-1]
    wt = -st_ * vx[-1] + ct_ * vy[-1] + 0.5 * h * om[-1]
    ma = sw.added_mass[-1]
    fn, ft = ma * u * wt, -0.5 * ma * wt * wt
    return {
        "water_momentum": momentum, "water_energy": energy,
        "tail_force": np.array([-fn * st_ + ft * ct_, fn * ct_ + ft * st_]),
        "tail_power": 0.5 * ma * u * wt * wt, "tail_normal_velocity": wt,
        "tail_tangential_velocity": u,
    }  # fmt: skip


REACTIVE = Term("reactive", ReactiveParams, reactive_term, build_reactive, budget=reactive_budget)
