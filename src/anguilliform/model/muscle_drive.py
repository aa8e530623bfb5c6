"""The muscles on the body (spec §5, §7): per active joint a left and a right muscle whose length
and velocity follow from the joint angle (S 36), whose calcium and stress evolve by (S 22-35)
(:func:`anguilliform.model.muscle._muscle_point`), and whose stresses set the preferred curvature
kappa_j = gain_R P_R - gain_L P_L (S 37) read by the joint term. The stimulus comes from the
segment (square-wave drive, spec §6) or from the CPG term, which runs before this one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba import njit

from . import cpg
from .muscle import _muscle_point
from .state import StateBlock, mechanics_offsets
from .term import DPSI, KAPPA, PSI, Samples, Term, f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = ["MUSCLES", "N_COEF", "N_EJ", "MuscleDriveParams", "muscle_joint_coefficients",
           "muscle_moments", "muscle_partials", "muscle_update", "side_geometry"]  # fmt: skip

N_COEF = 8  # rows of the muscle partials (muscle_partials)
N_EJ = 6  # rows of the per-muscle elimination coefficients (muscle_joint_coefficients)


class MuscleDriveParams(NamedTuple):
    """The muscles of the active joints; blocks Ca, Caf, P of (2, n_act) each in the state."""

    on: bool  # muscle or CPG drive with at least one active joint
    off: int  # offset of the muscle blocks in the state vector (StateLayout "calcium_free")
    act: np.ndarray  # (n_act,) int64 joint index of each muscle pair
    mpar: np.ndarray  # packed muscle parameters (MuscleParameters.as_array, SI)
    gain: np.ndarray  # (2, n_act) curvature per stress (1/(m Pa)), rows left, right (S 37)
    w: np.ndarray  # (n_act,) muscle arm (m)
    L0: float  # rest length of the preparation (m)
    scale: float  # strain scale from the body to the preparation (muscle.strain_scale, -)


def build(sw: Swimmer) -> MuscleDriveParams:
    on = bool(sw.n_act) and sw.config.drive.kind != "prescribed"
    gain = sw.gain if sw.n_act else np.zeros((2, 0))
    return MuscleDriveParams(
        on,
        sw.layout.block("calcium_free").start,
        np.array(sw.active if sw.n_act else [], dtype=np.int64),
        f64(sw.muscle.as_array()),
        f64(gain),
        f64(sw.arm if sw.n_act else []),
        float(sw.muscle.L0),
        float(sw.config.muscle.strain_scale),
    )


@njit(cache=True, error_model="numpy")
def side_geometry(h, w, ch, sh, dpsi, side, L0, scale):
    """Length L (m) and velocity V (m/s) of one muscle of the preparation, (S 36) mapped (spec §5).

    side 0: left, L = h cos(psi/2) + 2 w sin(psi/2); side 1: right, with -w. ``ch`` = cos(psi/2)
    and ``sh`` = sin(psi/2) are passed in so that both sides of a joint share them.
    """
    sg = 1.0 if side == 0 else -1.0
    length = h * ch + sg * 2.0 * w * sh
    vel = (-0.5 * h * sh + sg * w * ch) * dpsi
    return L0 + scale * L0 * (length / h - 1.0), scale * L0 * vel / h


@njit(cache=True, error_model="numpy", inline="always")
def muscle_term(p, t, y, dy, ctx):
    """Muscle rates into dy; their curvature (S 37) into the KAPPA row."""
    if not p.on:
        return
    # fields bound to locals once: an array read from a tuple inside a loop costs a refcount pair
    act, w, mpar, gain, stim = p.act, p.w, p.mpar, p.gain, ctx.stim
    psi, dpsi, kappa = ctx.kin[PSI], ctx.kin[DPSI], ctx.load[KAPPA]
    h, L0, scale, base = ctx.h, p.L0, p.scale, p.off
    nact = act.shape[0]
    nm = 2 * nact
    for k in range(nact):
        j = act[k]
        ch, sh = np.cos(0.5 * psi[j]), np.sin(0.5 * psi[j])
        for side in range(2):
            Lx, Vx = side_geometry(h, w[k], ch, sh, dpsi[j], side, L0, scale)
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


# ---- the muscles' part of the W-methods' implicit operator T (numerics/wsolve.py) ---------------
@njit(cache=True, error_model="numpy")
def muscle_partials(t, y, p, coef):
    """Partial derivatives of each muscle's rates at (t, y), by forward differences, into coef
    (N_COEF, 2 n_act): dCa'/dCa, dCaf'/dCaf, dP'/dP, dP'/dpsi, dP'/dpsi' (psi: its joint's angle),
    dCa'/dCaf, dCaf'/dCa, dP'/dCaf; ``p`` the whole SwimmerParams (the chain, the segment's
    stimulus, or the CPG's).

    They are the muscle rows of the W-matrix T: the series elastic element makes the stress a stiff
    spring on the joint while the muscle is active ((S 27-35) through (S 36)); the calcium pair
    (S 33-34) and its drive of the stress (S 29-32) complete the chain calcium -> stress -> joint
    moment (S 37), so that the stress reaching the stiff joints is implicit in every stage.
    """
    ms = p.terms.muscles
    n, h, act, stim, mpar, w, L0, scale = (
        p.chain.n, p.chain.h, ms.act, p.stim, ms.mpar, ms.w, ms.L0, ms.scale,
    )  # fmt: skip
    iphi, _, _, iom, _ = mechanics_offsets(n)
    nact = act.shape[0]
    nm = 2 * nact
    base = ms.off
    if p.terms.cpg.on:  # the stimulus is a function of the oscillator phases (docs/cpg.md)
        stim = np.empty(nm)
        off = p.terms.cpg.off
        cpg.cpg_stimulus(y[off : off + nact], p.terms.cpg.duty, stim)
    eps = 1e-7
    for k in range(nact):
        j = act[k]
        psi = y[iphi + j + 1] - y[iphi + j]
        dpsi = y[iom + j + 1] - y[iom + j]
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


@njit(cache=True, error_model="numpy", inline="always")
def muscle_joint_coefficients(p, EI, hg, coef, cj, ej):
    """Per muscle, ej (N_EJ, 2 n_act): its moment per unit stress e (the joint's moment
    EI_j (psi_j/h - kappa_j), ``EI`` the elastic term's, with kappa from (S 37)), 1/(1 - hg dP'/dP),
    and the inverse of the calcium pair's 2 x 2 block I - hg [[dCa'/dCa, dCa'/dCaf], [dCaf'/dCa,
    dCaf'/dCaf]] (rows 2-5: i00, i01, i10, i11); each active muscle's share added to its joint's
    coefficient cj (after the elastic share)."""
    act, gain = p.act, p.gain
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


@njit(cache=True, error_model="numpy", inline="always")
def muscle_moments(p, n, hg, coef, ej, b, tau):
    """Add the joint moments of the muscles' eliminated stresses, for a right-hand side b of
    (I - hg T) u = b, to the torques tau (N) on the link angles (the calcium pair solved first)."""
    iphi = mechanics_offsets(n)[0]
    act, base = p.act, p.off
    nact = act.shape[0]
    nm = 2 * nact
    for k in range(nact):
        j = act[k]
        dq = b[iphi + j + 1] - b[iphi + j]
        mom = 0.0
        for side in range(2):
            i = side * nact + k
            ucf = ej[4, i] * b[base + i] + ej[5, i] * b[base + nm + i]  # calcium pair first
            bp = b[base + 2 * nm + i] + hg * coef[7, i] * ucf
            mom += hg * ej[0, i] * (bp + hg * coef[3, i] * dq) * ej[1, i]
        tau[j] += mom
        tau[j + 1] -= mom


@njit(cache=True, error_model="numpy", inline="always")
def muscle_update(p, n, hg, coef, ej, b, u):
    """The muscles' entries of u = (I - hg T)^{-1} b once u's mechanics are known: the calcium pair,
    then the stress u_P = (b_P + hg (P_Caf u_Caf + P_psi du_q + P_psi' du_v)) / (1 - hg P_P)."""
    iphi, _, _, iom, _ = mechanics_offsets(n)
    act, base = p.act, p.off
    nact = act.shape[0]
    nm = 2 * nact
    for k in range(nact):
        j = act[k]
        dq = u[iphi + j + 1] - u[iphi + j]
        dv = u[iom + j + 1] - u[iom + j]
        for side in range(2):
            i = side * nact + k
            ip = base + 2 * nm + i
            bca, bcf = b[base + i], b[base + nm + i]
            u[base + i] = ej[2, i] * bca + ej[3, i] * bcf
            ucf = ej[4, i] * bca + ej[5, i] * bcf
            u[base + nm + i] = ucf
            bp = b[ip] + hg * coef[7, i] * ucf
            u[ip] = (bp + hg * (coef[3, i] * dq + coef[4, i] * dv)) * ej[1, i]


_BLOCKS = ("calcium_free", "calcium_bound", "stress")


def state(sw: Swimmer) -> tuple[StateBlock, ...]:
    """Ca, Caf and P (2, n_act) each, row 0 left (empty without muscles); the stresses' tolerance
    is scaled by P0 (Pa)."""
    m = sw.n_act
    joints = [int(j) + 1 for j in sw.active[:m]] if m else []
    return tuple(
        StateBlock(name, (2, m), tuple(f"{name}[{side}, joint {j}]" for side in ("left", "right")
                                       for j in joints), sw.muscle.P0 if name == "stress" else 1.0)
        for name in _BLOCKS
    )  # fmt: skip


def curvature(sw: Swimmer, samples: Samples) -> np.ndarray | None:
    """The muscles' curvature kappa_j = gain_R P_R - gain_L P_L (S 37), (n_t, N-1) (1/m)."""
    if not sw.n_act:
        return None
    p = samples.state["stress"]  # (2, n_act, n_t)
    kappa = np.zeros((samples.T.size, sw.n - 1))
    kappa[:, sw.active] = (sw.gain[1][:, None] * p[1] - sw.gain[0][:, None] * p[0]).T
    return kappa


def variables(sw: Swimmer, samples: Samples) -> dict[str, tuple]:
    """Stimulus, calcium, stress, length, lengthening rate and force of every muscle (time, side,
    joint), zero at joints without muscles."""
    if not sw.muscle_driven:
        return {}
    st = samples.state
    psi = np.diff(samples.phi, axis=1)  # joint angles (rad), (n_t, N-1)
    dpsi = np.diff(samples.omega, axis=1)  # their rates (rad/s)
    nt, nj = psi.shape
    act = sw.active
    full = lambda: np.zeros((nt, 2, nj))
    ca, caf, p, stim, lm, vm, force = (full() for _ in range(7))
    if sw.n_act:
        ca[:, :, act] = np.moveaxis(st["calcium_free"], -1, 0)
        caf[:, :, act] = np.moveaxis(st["calcium_bound"], -1, 0)
        p[:, :, act] = np.moveaxis(st["stress"], -1, 0)
        if sw.cpg:
            stim[:, :, act] = cpg.stimulus_series(sw, st["cpg_phase"])
        else:
            stim[:, :, act] = sw.activation.stimulus(samples.T)
        # force that produces each side's share of the preferred curvature (spec §9)
        force[:, :, act] = (sw.EI[act] / sw.arm) * sw.gain * p[:, :, act]
    # (S 36) mapped onto the preparation (spec §5), vectorised over time
    w = sw.b_joint / 2.0 if sw.config.muscle.arm == "half_width" else sw.b_joint.copy()
    L0, scale, h = sw.muscle.L0, sw.config.muscle.strain_scale, sw.h
    ch, sh = np.cos(0.5 * psi), np.sin(0.5 * psi)
    for side in (0, 1):  # the compiled term's own formula, evaluated by numpy over (n_t, N-1)
        lm[:, side], vm[:, side] = side_geometry.py_func(h, w, ch, sh, dpsi, side, L0, scale)
    dims = ("time", "side", "joint")
    flags = {
        "long_name": "joint carries muscles",
        "flag_values": np.array([0, 1], np.int8),
        "flag_meanings": "no_muscle muscle",
    }

    def var(values: Any, units: str, long_name: str) -> tuple:
        return (dims, values, {"units": units, "long_name": long_name})

    return {
        "activation": var(stim, "1", "stimulus on (1) / off (0)"),
        "calcium_free": var(ca, "1", "free calcium Ca"),
        "calcium_bound": var(caf, "1", "filament-bound calcium Caf"),
        "stress": var(p, "Pa", "muscle stress P"),
        "muscle_length": var(lm, "m", "length mapped onto the preparation"),
        "muscle_velocity": var(vm, "m/s", "lengthening rate (preparation)"),
        "muscle_force": var(force, "N", "muscle force f_X of spec §9"),
        "has_muscle": (("joint",), np.isin(np.arange(nj), act).astype(np.int8), flags),
    }


MUSCLES = Term("muscles", MuscleDriveParams, muscle_term, build, state=state, curvature=curvature,
               variables=variables)  # fmt: skip
