"""The muscle model on its own (spec §5)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from anguilliform import muscle_parameters
from anguilliform.experiments.protocols import (
    dataset_traces,
    fit_muscle,
    isometric,
    run_muscle,
    sine,
)
from anguilliform.model.muscle import _muscle_point, solve_pdot
from anguilliform.units import MM

PAR = muscle_parameters("sine")
MU, A_SH, A_LN, A_MAX = PAR.mu_s, PAR.alpha_m, PAR.alpha_p, PAR.alpha_max


def _alpha(vc, a_sh=A_SH, a_ln=A_LN, a_max=A_MAX):
    a = 1 + a_sh * vc if vc < 0 else 1 + a_ln * vc
    return min(max(a, 0.0), a_max)


def _brent_root(A, kP, V):
    f = lambda x: x - A * _alpha(V - x / MU) + kP
    lo, hi = -kP - 1.0, A * A_MAX - kP + 1.0
    return brentq(f, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)


@settings(max_examples=400, deadline=None)
@given(
    A=st.floats(0, 1e6),
    kP=st.floats(0, 1e6),
    V=st.one_of(st.floats(-0.05, 0.05), st.floats(-3e-3, 3e-3), st.floats(-1e-6, 1e-6)),
)
def test_pdot_matches_brentq(A, kP, V):
    x, branch = solve_pdot(A, kP, V, MU, A_SH, A_LN, A_MAX)
    ref = _brent_root(A, kP, V)
    assert abs(x - ref) <= 1e-12 * max(abs(ref), A, kP, 1.0)
    vc = V - x / MU
    tol = 1e-12 * (abs(V) + max(abs(x), A, kP) / MU) + 1e-300
    expect = {
        0: vc <= -1 / A_SH + tol,
        1: -1 / A_SH - tol <= vc < tol,
        2: -tol <= vc <= (A_MAX - 1) / A_LN + tol,
        3: vc >= (A_MAX - 1) / A_LN - tol,
    }
    assert expect[branch]


def test_every_branch_is_reached():
    rng = np.random.default_rng(1)
    seen = set()
    for _ in range(3000):
        A, kP, V = rng.uniform(0, 1e6), rng.uniform(0, 1e6), rng.uniform(-0.005, 0.005)
        x, b = solve_pdot(A, kP, V, MU, A_SH, A_LN, A_MAX)
        assert abs(x - _brent_root(A, kP, V)) <= 1e-12 * max(A, kP, 1.0)
        seen.add(b)
    assert seen == {0, 1, 2, 3}


@pytest.mark.parametrize("protocol", ["isometric", "sine"])
def test_bounds_and_site_conservation(protocol):
    ds = isometric() if protocol == "isometric" else sine(phases=(0.0, 0.3, 0.6))
    ca, caf, p = ds.calcium_free.values, ds.calcium_bound.values, ds.stress.values
    assert caf.min() >= -1e-12 and caf.max() <= 1 + 1e-12
    assert ca.min() >= -1e-12
    assert p.min() >= -1e-9 * PAR.P0
    # (S 22-26): SR calcium C - Ca - Caf lies in [0, S] and filament sites 1 - Caf in [0, 1]
    sr = PAR.C - ca - caf
    assert sr.min() >= -1e-12 and sr.max() <= PAR.S
    assert caf.max() > 0.5  # the protocol really activates


def test_isometric_steady_state():
    L = PAR.L0
    t = np.linspace(0, 3.0, 3001)
    ds = run_muscle(PAR, t, L, 0.0, [(0.0, 10.0)])
    # kinetics' fixed point with the stimulus on: Ca + Caf = C and (k4 Caf - k3 Ca)(1 - Caf) = 0
    cand = PAR.C * PAR.k3 / (PAR.k3 + PAR.k4)
    caf_inf = min(cand, 1.0)
    lam = lambda P: min(max(1 + PAR.lambda2 * (L - PAR.ls0 - P / PAR.mu_s - PAR.lc0) ** 2, 0), 1)
    p_inf = brentq(lambda P: P - PAR.P0 * lam(P) * 1.0 * caf_inf, 0, 2 * PAR.P0)
    assert ds.calcium_bound.values[-1] == pytest.approx(caf_inf, rel=1e-6)
    assert ds.stress.values[-1] == pytest.approx(p_inf, rel=1e-6)


def test_lambda_plateau_at_middle_length():
    ds = isometric()
    mid = ds.sel(length=2.7 * MM, method="nearest")
    k = int(np.argmax(mid.stress.values))
    assert abs(float(mid.force_length_factor.values[k]) - 0.86) < 0.02


@pytest.mark.parametrize("velocity_dependence", [False, True])
def test_relaxation_rate_with_caf_held_fixed(velocity_dependence):
    par = PAR.with_(
        length_dependence=False, constant_lambda=0.86, velocity_dependence=velocity_dependence
    ).as_array()
    caf = 0.7
    A = PAR.k5 * PAR.P0 * 0.86 * caf
    # isometric rise: P' > 0 so v_c = -P'/mu < 0 (shortening branch of (S 35))
    rate = PAR.k5 / (1 + A * PAR.alpha_m / PAR.mu_s) if velocity_dependence else PAR.k5
    p_inf = PAR.P0 * 0.86 * caf
    sol = solve_ivp(
        lambda t, p: [_muscle_point(0.0, caf, p[0], PAR.L0, 0.0, 0.0, par)[2]],
        (0, 0.1),
        [0.0],
        rtol=1e-11,
        atol=1e-9,
        dense_output=True,
    )
    t = np.linspace(0.01, 0.1, 10)
    np.testing.assert_allclose(sol.sol(t)[0], p_inf * (1 - np.exp(-rate * t)), rtol=1e-7)


@pytest.mark.slow  # 40 s; a one-rate fit of synthetic traces runs by default (test_cli_muscle)
def test_fit_recovers_rate_constants():
    true = PAR
    rng = np.random.default_rng(42)
    traces = dataset_traces(isometric(true, duration=0.8, dt=2e-3))
    traces += dataset_traces(sine(true, phases=(0.1,), n_cycles=2, dt=2e-3))
    noisy = []
    for tr in traces:
        noise = 0.01 * tr.stress.max() * rng.standard_normal(tr.stress.size)
        noisy.append(type(tr)(tr.time, tr.length, tr.stimulus, tr.stress + noise))
    names = ("k1", "k2", "k3", "k4")
    start = {n: getattr(true, n) * f for n, f in zip(names, (1.3, 0.7, 1.3, 0.7), strict=True)}
    res = fit_muscle(noisy, names, base=true, start=start)
    for n, v in zip(names, res.values, strict=True):
        assert v == pytest.approx(getattr(true, n), rel=0.02), n
    assert np.all(res.stderr > 0)


def test_work_loop_signs():
    ds = sine(phases=(0.2, 0.77))
    best, lengthening = ds.work.values
    # stimulus at phase 0.77 lies in [0.77, 1.13] of the cycle: entirely while the muscle lengthens
    assert lengthening < 0
    assert best > 0
