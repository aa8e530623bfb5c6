"""The prescribed preferred curvature of the kinematic drive (spec §8): a travelling sine wave,
optionally ramped in over ``drive.ramp_time``; a source of ``kappa`` for the joint term."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from .term import KAPPA, Samples, Term, f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = ["PRESCRIBED", "PrescribedParams", "add_prescribed_curvature", "prescribed_curvature"]


class PrescribedParams(NamedTuple):
    """kappa(s, t) = offset + r(t) K sin(k s - omega t) (spec §8), with the joints' k s entering
    only through sin(k s) and cos(k s)."""

    on: bool  # drive.kind == "prescribed"
    K: float  # amplitude (1/m)
    omega: float  # angular frequency (rad/s)
    ramp: float  # ramp time (s); r(t) = (1 - cos(pi t / ramp)) / 2 for t < ramp
    offset: float  # constant curvature (1/m)
    sin_ks: np.ndarray  # (N-1,) sin(k s_j), k = 2 pi / lambda (1/m), s_j the joints' arc length (m)
    cos_ks: np.ndarray  # (N-1,) cos(k s_j)


def build(sw: Swimmer) -> PrescribedParams:
    c = sw.config
    d = c.drive
    kwave = float(2 * np.pi / (d.wavelength * c.body.length))
    return PrescribedParams(
        d.kind == "prescribed",
        float(d.amplitude),
        float(2 * np.pi * d.frequency),
        float(d.ramp_time),
        float(d.offset),
        f64(np.sin(kwave * sw.s_joint)),
        f64(np.cos(kwave * sw.s_joint)),
    )


@njit(cache=True, error_model="numpy")
def prescribed_curvature(t, K, kwave, omega, ramp, offset, s_joint):
    """Preferred curvature of spec §8 at joints (1/m): offset + r(t) K sin(k s − ω t)."""
    out = np.zeros(s_joint.shape[0])
    add_prescribed_curvature(
        t, K, omega, ramp, offset, np.sin(kwave * s_joint), np.cos(kwave * s_joint), out
    )
    return out


@njit(cache=True, error_model="numpy")
def add_prescribed_curvature(t, K, omega, ramp, offset, sin_ks, cos_ks, kappa):
    """Add :func:`prescribed_curvature` into ``kappa`` (N-1,), with no temporary array, from
    sin(k s_j) and cos(k s_j) (N-1,) by the sine addition formula
    sin(k s - omega t) = sin(k s) cos(omega t) - cos(k s) sin(omega t): two sines per call instead
    of one per joint (ark4 evaluates the wave 11-12 times a step; docs/performance.md). It agrees
    with the direct formula to rounding: a few ulp of K (1 + k s + omega t), the direct formula's
    phase itself being rounded to ulp(omega t) (tests/test_prescribed.py)."""
    r = 1.0
    if ramp > 0.0 and t < ramp:
        r = 0.5 * (1.0 - np.cos(np.pi * t / ramp))
    rk = r * K
    so = np.sin(omega * t)
    co = np.cos(omega * t)
    for j in range(sin_ks.shape[0]):
        kappa[j] += offset + rk * (sin_ks[j] * co - cos_ks[j] * so)


@njit(cache=True, error_model="numpy", inline="always")
def prescribed_term(p, t, y, dy, ctx):
    """Add the prescribed curvature into the KAPPA row."""
    if p.on:
        add_prescribed_curvature(
            t, p.K, p.omega, p.ramp, p.offset, p.sin_ks, p.cos_ks, ctx.load[KAPPA]
        )


def curvature(sw: Swimmer, samples: Samples) -> np.ndarray | None:
    """The prescribed curvature (spec §8) at the sampled times, (n_t, N-1) (1/m), by the direct
    formula offset + r(t) K sin(k s - omega t) (the kernel's sine addition agrees to rounding)."""
    d = sw.config.drive
    if d.kind != "prescribed":
        return None
    T = samples.T
    k, om = 2 * np.pi / (d.wavelength * sw.config.body.length), 2 * np.pi * d.frequency
    r = np.ones_like(T)
    if d.ramp_time > 0:
        r = np.where(T < d.ramp_time, 0.5 * (1 - np.cos(np.pi * T / d.ramp_time)), 1.0)
    return d.offset + r[:, None] * d.amplitude * np.sin(k * sw.s_joint[None, :] - om * T[:, None])


PRESCRIBED = Term("prescribed", PrescribedParams, prescribed_term, build, curvature=curvature)
