"""The compiled Rosenbrock-W integrator 'rosw': its O(N) linear solve against dense
linear algebra, the CPG drive, the method auto picks. Its order of convergence, agreement with
dopri5, error control, step cap and golden metrics: tests/test_integrators.py."""

import numpy as np
import pytest

from anguilliform import Swimmer, load_config, simulate
from anguilliform.model import rhs as K
from anguilliform.numerics import integrate as I
from anguilliform.numerics import policy
from anguilliform.numerics import wsolve as W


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
