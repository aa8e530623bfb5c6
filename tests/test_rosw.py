"""The compiled Rosenbrock-W integrator 'rosw': its O(N) linear solve against dense
linear algebra, order of convergence, agreement with the explicit methods, error control."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from anguilliform import Swimmer, load_config, simulate
from anguilliform.model import rhs as K
from anguilliform.numerics import integrate as I
from anguilliform.numerics import policy
from anguilliform.numerics import wsolve as W

from .golden import assert_within_solver_tolerance


def _w_matrix(sw, y, hg, stim):
    """(I - hg T)^{-1} column by column through the banded solve, and the T it implies."""
    args = sw.kernel_args(stim)
    n, nm, ns = sw.n, stim.size, y.size
    coef, cj, ej = np.zeros((W.N_COEF, nm)), np.empty(n - 1), np.zeros((W.N_EJ, nm))
    if nm:
        I.muscle_partials(0.1, y, args, coef)
    ab, x = np.empty((3 * n - 2, 7)), np.empty(3 * n - 2)
    I.chain_factor(args, y[2 : n + 2].copy(), hg, coef, cj, ej, ab)
    inv = np.empty((ns, ns))
    for k in range(ns):
        e = np.zeros(ns)
        e[k] = 1.0
        I.chain_solve(args, hg, coef, cj, ej, ab, x, e, inv[:, k])
    return inv, (np.eye(ns) - np.linalg.inv(inv)) / hg


@pytest.mark.parametrize("target", ["joint", "absolute"])
def test_banded_solve_is_the_dense_solve_with_the_exact_jacobian(target):
    # rotated straight chain at rest, fluid off, no drive: the rhs is exactly T there
    cfg = load_config(
        "prescribed",
        {
            "simulation.n_links": 12,
            "fluid.enabled": False,
            "drive.amplitude": 0.0,
            "body.damping_target": target,
        },
    )
    sw = Swimmer.from_config(cfg)
    y = sw.initial_state()
    y[2 : sw.n + 2] = 0.3
    args = sw.kernel_args(np.zeros(0))
    jac = I.fd_jacobian(0.1, y, K.rhs_kernel(0.1, y, args), args)
    hg = 1e-3
    inv, _ = _w_matrix(sw, y, hg, np.zeros(0))
    dense = np.linalg.inv(np.eye(y.size) - hg * jac)
    assert np.max(abs(inv - dense)) < 1e-7 * np.max(abs(dense))


def test_w_matrix_holds_the_muscle_stress_coupling():
    # active muscles (Ca, Caf > 0, P = 0): mechanical rows, the stress rows' dependence on the
    # mechanics, on P and on the bound calcium, and the calcium pair's own 2 x 2 block are exact in T
    sw = Swimmer.from_config(
        load_config("control", {"simulation.n_links": 12, "fluid.enabled": False})
    )
    n, nm = sw.n, 2 * sw.n_act
    y = sw.initial_state()
    y[2 : n + 2] = 0.3
    base = 2 * n + 4
    y[base : base + nm] = 0.5
    y[base + nm : base + 2 * nm] = 0.6
    stim = np.ones(nm)
    args = sw.kernel_args(stim)
    jac = I.fd_jacobian(0.1, y, K.rhs_kernel(0.1, y, args), args)
    _, T = _w_matrix(sw, y, 1e-3, stim)
    mech = np.r_[0 : 2 * n + 4]
    calcium = np.r_[base : base + 2 * nm]
    stress = np.r_[base + 2 * nm : base + 3 * nm]
    for rows, cols in (
        (mech, np.r_[mech, stress]),
        (stress, np.r_[mech, calcium[nm:], stress]),
        (calcium, calcium),
    ):
        scale = np.abs(jac[rows]).max(axis=1, keepdims=True)
        assert np.max(abs(T[rows][:, cols] - jac[rows][:, cols]) / scale) < 1e-5
    assert np.abs(jac[stress][:, calcium[nm:]]).max() > 0  # the Caf -> P coupling is there


def _fixed_step_error(n, h, t1=0.1):
    cfg = load_config("prescribed", {"simulation.n_links": n})
    sw = Swimmer.from_config(cfg)
    args = sw.kernel_args(np.zeros(0))
    y0 = sw.initial_state()
    ref = solve_ivp(
        lambda t, y: K.rhs_kernel(t, y, args),
        (0.0, t1),
        y0,
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
    ).y[:, -1]
    # huge tolerances: every step is accepted, max_step makes it exactly h
    big = np.full(y0.size, 1e6)
    _, y1, _, _, status, _ = I.rosw(0.0, t1, y0, np.array([t1]), 1e3, big, h, h, args)
    assert status == 0
    n2 = sw.n + 2
    return np.max(abs(y1[:n2] - ref[:n2]))


@pytest.mark.parametrize("n", [21, 60])
def test_order_of_convergence_is_three(n):
    # N = 60: h rho = 0.6..5 (rho ~ 1e4 /s), far beyond the explicit stability bound for the
    # largest steps: the stiff part is integrated implicitly without loss of order
    hs = 0.1 / np.array([20, 40, 80, 160])
    errs = [_fixed_step_error(n, h) for h in hs]
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert 2.7 < slope < 3.5, (slope, errs)


@pytest.mark.parametrize("n", [21, 84, pytest.param(200, marks=pytest.mark.slow)])
def test_agrees_with_dopri5_at_tight_tolerance(n):
    base = {
        "simulation.n_links": n,
        "simulation.t_end": 1.0,
        "simulation.rtol": 1e-8,
        "simulation.atol": 1e-11,
    }
    a = simulate(load_config("prescribed", {**base, "simulation.method": "rosw"}))
    b = simulate(load_config("prescribed", {**base, "simulation.method": "dopri5"}))
    pa, pb = a.dataset.phi.values, b.dataset.phi.values
    assert np.max(abs(pa - pb)) < 1e-5 * np.max(abs(pb))
    ma, mb = a.metrics(), b.metrics()
    assert math.isclose(ma["swim_speed"], mb["swim_speed"], rel_tol=1e-5)


def test_error_control_follows_rtol():
    base = {"simulation.n_links": 21, "simulation.t_end": 1.0}
    ref = simulate(
        load_config(
            "prescribed",
            {
                **base,
                "simulation.method": "DOP853",
                "simulation.rtol": 1e-11,
                "simulation.atol": 1e-14,
            },
        )
    )
    errs, nfev = [], []
    for rtol in (1e-4, 1e-6):
        r = simulate(
            load_config(
                "prescribed", {**base, "simulation.method": "rosw", "simulation.rtol": rtol}
            )
        )
        errs.append(np.max(abs(r.dataset.phi.values - ref.dataset.phi.values)))
        nfev.append(r.nfev)
    # order 3 with an order-2 estimate: error ~ rtol (to within the global accumulation)
    assert errs[1] < errs[0] / 20
    assert errs[1] < 100 * 1e-6
    assert nfev[1] > nfev[0]


def test_step_cap_ends_the_loop():
    sw = Swimmer.from_config(load_config("prescribed"))
    y0 = sw.initial_state()
    out = I.rosw(
        0.0,
        1.0,
        y0,
        np.array([1.0]),
        1e-6,
        sw.atol_vector(),
        1e-3,
        1e-4,
        sw.kernel_args(np.zeros(0)),
        10,
    )
    assert out[4] == I.TOO_MANY_STEPS
    assert 0.0 < out[5] < 1.0


@pytest.mark.parametrize("name", ["prescribed", "control"])
def test_rosw_reproduces_golden_metrics_within_tolerance(name):
    got = simulate(load_config(name, {"simulation.method": "rosw"})).metrics()
    assert_within_solver_tolerance(name, got)


def test_rosw_with_cpg_drive_agrees_with_dopri5():
    base = {"simulation.t_end": 2.0, "simulation.stop": "t_end"}
    a = simulate(load_config("cpg_feedback", {**base, "simulation.method": "rosw"}))
    b = simulate(load_config("cpg_feedback", {**base, "simulation.method": "dopri5"}))
    assert np.max(abs(a.dataset.phi.values - b.dataset.phi.values)) < 1e-4


@pytest.mark.parametrize(
    ("preset", "n", "method"),
    [
        ("prescribed", 21, "dopri5"),
        ("prescribed", 60, "ark4"),
        ("prescribed", 100, "ark4"),
        ("control", 21, "dopri5"),
        ("control", 50, "ark4"),
        ("control", 200, "ark4"),
        ("cpg_feedback", 100, "rkc"),
        ("cpg_feedback", 300, "rosw"),
    ],
)
def test_auto_picks_the_method_measured_fastest(preset, n, method):
    # docs/performance.md: the scaling table, both drives, methods interleaved
    sw = Swimmer.from_config(load_config(preset, {"simulation.n_links": n}))
    assert policy.solver_method(sw) == method
