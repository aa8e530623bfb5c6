"""The prescribed preferred curvature (spec §8) against its formula, term by term."""

from __future__ import annotations

import numpy as np
import pytest

from anguilliform import load_config
from anguilliform.model import Swimmer
from anguilliform.model.prescribed import add_prescribed_curvature, prescribed_curvature


def _direct(t, K, kwave, omega, ramp, offset, s):
    """kappa = offset + r(t) K sin(k s - omega t), r the cosine ramp (spec §8), in numpy."""
    r = 0.5 * (1.0 - np.cos(np.pi * t / ramp)) if ramp > 0.0 and t < ramp else 1.0
    return offset + r * K * np.sin(kwave * s - omega * t)


@pytest.mark.parametrize("t", [0.0, 0.137, 0.5, 1.0, 3.71, 99.99])
def test_sine_addition_equals_the_direct_formula_to_rounding(t):
    s = np.linspace(0.002, 0.208, 99)
    K, kwave, omega, ramp, offset = 24.0, 2 * np.pi / 0.21, 2 * np.pi * 1.3, 1.0, 0.7
    got = prescribed_curvature(t, K, kwave, omega, ramp, offset, s)
    # the phase k s - omega t is itself rounded to ulp(omega t): at t = 100 s, ~1e-13 rad
    tol = 8 * np.finfo(float).eps * K * (1.0 + kwave * s.max() + omega * t)
    np.testing.assert_allclose(got, _direct(t, K, kwave, omega, ramp, offset, s), rtol=0, atol=tol)


def test_the_term_adds_the_preset_wave_into_kappa():
    over = {"simulation.n_links": 30, "drive.ramp_time": 1.0, "drive.offset": 0.5}
    sw = Swimmer.from_config(load_config("prescribed", over))
    pr = sw.kernel_args(np.zeros(2 * sw.n_act)).terms.prescribed
    d = sw.config.drive
    kap = np.full(sw.n - 1, 0.25)  # adds, does not overwrite
    t = 0.8  # inside the ramp
    add_prescribed_curvature(t, pr.K, pr.omega, pr.ramp, pr.offset, pr.sin_ks, pr.cos_ks, kap)
    want = 0.25 + _direct(
        t,
        d.amplitude,
        2 * np.pi / (d.wavelength * sw.config.body.length),
        2 * np.pi * d.frequency,
        d.ramp_time,
        d.offset,
        sw.s_joint,
    )
    np.testing.assert_allclose(kap, want, rtol=0, atol=1e-13 * d.amplitude)
