"""The prescribed preferred curvature of the kinematic drive (spec §8): a travelling sine wave,
optionally ramped in over ``drive.ramp_time``; a source of ``kappa`` for the joint term."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from .term import KAPPA, Term, f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = ["PRESCRIBED", "PrescribedParams", "add_prescribed_curvature", "prescribed_curvature"]


class PrescribedParams(NamedTuple):
    """kappa(s, t) = offset + r(t) K sin(k s - omega t) (spec §8)."""

    on: bool  # drive.kind == "prescribed"
    K: float  # amplitude (1/m)
    kwave: float  # wavenumber 2 pi / lambda (1/m)
    omega: float  # angular frequency (rad/s)
    ramp: float  # ramp time (s); r(t) = (1 - cos(pi t / ramp)) / 2 for t < ramp
    offset: float  # constant curvature (1/m)
    s_joint: np.ndarray  # (N-1,) arc length of the joints (m)


def build(sw: Swimmer) -> PrescribedParams:
    c = sw.config
    d = c.drive
    return PrescribedParams(
        d.kind == "prescribed", float(d.amplitude), float(2 * np.pi / (d.wavelength * c.body.length)),
        float(2 * np.pi * d.frequency), float(d.ramp_time), float(d.offset), f64(sw.s_joint),
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def prescribed_curvature(t, K, kwave, omega, ramp, offset, s_joint):
    """Preferred curvature of spec §8 at joints (1/m): offset + r(t) K sin(k s − ω t)."""
    out = np.zeros(s_joint.shape[0])
    add_prescribed_curvature(t, K, kwave, omega, ramp, offset, s_joint, out)
    return out


@njit(cache=True, error_model="numpy")
def add_prescribed_curvature(t, K, kwave, omega, ramp, offset, s_joint, kappa):
    """Add :func:`prescribed_curvature` into ``kappa`` (N-1,), with no temporary array."""
    r = 1.0
    if ramp > 0.0 and t < ramp:
        r = 0.5 * (1.0 - np.cos(np.pi * t / ramp))
    for j in range(s_joint.shape[0]):
        kappa[j] += offset + r * K * np.sin(kwave * s_joint[j] - omega * t)


@njit(cache=True, error_model="numpy", inline="always")
def prescribed_term(p, t, y, dy, ctx):
    """Add the prescribed curvature into the KAPPA row."""
    if p.on:
        add_prescribed_curvature(t, p.K, p.kwave, p.omega, p.ramp, p.offset, p.s_joint,
                                 ctx.load[KAPPA])  # fmt: skip


PRESCRIBED = Term("prescribed", PrescribedParams, prescribed_term, build)
