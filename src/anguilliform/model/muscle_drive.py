"""The muscles on the body (spec §5, §7): per active joint a left and a right muscle whose length
and velocity follow from the joint angle (S 36), whose calcium and stress evolve by (S 22-35)
(:func:`anguilliform.model.muscle._muscle_point`), and whose stresses set the preferred curvature
kappa_j = gain_R P_R - gain_L P_L (S 37) read by the joint term. The stimulus comes from the
segment (square-wave drive, spec §6) or from the CPG term, which runs before this one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from .muscle import _muscle_point
from .term import DPSI, KAPPA, PSI, Term, f64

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


MUSCLES = Term("muscles", MuscleDriveParams, muscle_term, build)
