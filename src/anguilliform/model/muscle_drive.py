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
from .state import StateBlock
from .term import DPSI, KAPPA, PSI, Samples, Term, f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = ["MUSCLES", "MuscleDriveParams", "side_geometry"]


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
