"""The compiled integrators as one suite over the methods (numerics/contract.py): the one
signature and result, the status enumeration, the order conditions of the explicit and additive
tables, fixed-step order of convergence per method,
agreement with dopri5 at tight tolerance, error control, the step cap and the golden metrics.
Method-specific properties stay in tests/test_ark.py (its tables, dense output, the CPG drive),
tests/test_rosw.py (the W-matrix) and tests/test_numerics.py (one step against scipy's RK45)."""

import functools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from anguilliform import Swimmer, load_config, simulate
from anguilliform.driver import errors as R
from anguilliform.driver.errors import result_status
from anguilliform.model import rhs as K
from anguilliform.numerics import integrate as I
from anguilliform.numerics import tableaux as T
from anguilliform.numerics.status import Status

from .golden import assert_within_solver_tolerance

METHODS = sorted(I.METHODS)


def _call(method, t0, t1, y0, t_eval, rtol, atol, h0, max_step, max_steps, args):
    """One call of ``method`` through the contract."""
    opts = I.Options(rtol, atol, h0, max_step, max_steps)
    return I.METHODS[method](t0, t1, y0, t_eval, opts, np.zeros(y0.size + 2), args)


def test_status_values_are_distinct_from_the_run_statuses():
    values = [int(s) for s in Status]
    assert len(set(values)) == len(values)
    run = {R.FINISHED, R.FAILED, R.STEP_CAP, R.INTERRUPTED}
    assert not set(values) & run
    assert result_status(Status.OK) == R.FINISHED
    assert result_status(Status.TOO_MANY_STEPS) == R.STEP_CAP
    assert result_status(Status.BUDGET, capped=True) == R.STEP_CAP
    assert result_status(Status.BUDGET) == R.INTERRUPTED
    assert result_status(Status.NON_FINITE) == result_status(Status.STEP_TOO_SMALL) == R.FAILED


@pytest.mark.parametrize("method", METHODS)
def test_every_method_returns_the_one_outcome(method):
    sw = Swimmer.from_config(load_config("prescribed", {"simulation.n_links": 11}))
    y0 = sw.initial_state()
    t_eval = np.array([0.005, 0.01])
    out = _call(method, 0.0, 0.01, y0, t_eval, 1e-6, sw.atol_vector(), 1e-4, np.inf, 10**6,
                sw.kernel_args(np.zeros(0)))  # fmt: skip
    assert isinstance(out, I.Outcome)
    assert out.status == Status.OK and isinstance(out.status, Status)
    assert out.n_eval == 2 and out.Y.shape == (y0.size, 2) and out.t == 0.01
    assert out.nfev > 0 and out.n_steps > 0 and out.h_last > 0 and out.h_next > 0
    np.testing.assert_allclose(out.Y[:, -1], out.y, rtol=1e-10, atol=1e-12)


def _trees(order):
    """The rooted trees with ``order`` nodes, each as the sorted tuple of its subtrees."""
    if order == 1:
        return [()]
    found = set()

    def forests(nodes, smallest):  # multisets of trees with ``nodes`` nodes in all
        if nodes == 0:
            yield ()
            return
        for k in range(1, nodes + 1):
            for t in _trees(k):
                if (k, t) >= smallest:
                    for rest in forests(nodes - k, (k, t)):
                        yield (t, *rest)

    for f in forests(order - 1, (0, ())):
        found.add(tuple(sorted(f)))
    return sorted(found)


def _size(t):
    return 1 + sum(_size(u) for u in t)


def _density(t):
    return _size(t) * math.prod(_density(u) for u in t)


def _weights(a, t):
    """The elementary weight vector of tree t: the product over subtrees u of a @ weights(u)."""
    out = np.ones(a.shape[0])
    for u in t:
        out = out * (a @ _weights(a, u))
    return out


def _explicit_tables():
    dp, ark = T.DORMAND_PRINCE, T.ARK436L2SA
    a6 = np.zeros((6, 6))
    a6[:, :5] = dp.a
    a7 = np.zeros((7, 7))  # with the first-same-as-last stage, its row b
    a7[:6, :6], a7[6, :6] = a6, dp.b
    b_hat = np.r_[dp.b, 0.0] + dp.e
    ai = ark.ai + np.diag(np.r_[0.0, np.full(5, ark.gamma)])  # ESDIRK: explicit first stage
    return {
        "dopri5": (a6, dp.c, dp.b, dp.order),
        "dopri5 embedded": (a7, np.r_[dp.c, 1.0], b_hat, dp.error_order),
        "ark4 explicit": (ark.ae, ark.c, ark.b, ark.order),
        "ark4 implicit": (ai, ark.c, ark.b, ark.order),
        "ark4 explicit embedded": (ark.ae, ark.c, ark.b_hat, ark.error_order),
        "ark4 implicit embedded": (ai, ark.c, ark.b_hat, ark.error_order),
    }


@pytest.mark.parametrize("name", sorted(_explicit_tables()))
def test_tables_satisfy_the_order_conditions(name):
    # Butcher's conditions b . Phi(t) = 1 / gamma(t) for every rooted tree up to the order (1, 1,
    # 2, 4, 9 trees), and not all of them at the next order (the order is not higher)
    a, c, b, order = _explicit_tables()[name]
    assert np.allclose(a.sum(axis=1), c, atol=1e-14)
    assert [len(_trees(k)) for k in range(1, 6)] == [1, 1, 2, 4, 9]
    for k in range(1, order + 1):
        for t in _trees(k):
            assert abs(b @ _weights(a, t) - 1 / _density(t)) < 1e-13, (k, t)
    assert max(abs(b @ _weights(a, t) - 1 / _density(t)) for t in _trees(order + 1)) > 1e-6


@functools.cache
def _start(kind, n):
    """(swimmer, kernel parameters, t0, y0): the prescribed swimmer from rest, or (``swimming``)
    with the fluid off from a swimming state at t0 = 1.3 s (Taylor's drag has |v| kinks, spec
    §8b, that cap any method's fixed-step order; the stiff modes sit on their slow manifold)."""
    if kind == "rest":
        sw = Swimmer.from_config(load_config("prescribed", {"simulation.n_links": n}))
        return sw, sw.kernel_args(np.zeros(0)), 0.0, sw.initial_state()
    over = {"simulation.n_links": n, "fluid.enabled": False}
    warm = simulate(load_config("prescribed", {**over, "simulation.t_end": 1.3,
                                               "simulation.stop": "t_end"}))  # fmt: skip
    sw = Swimmer.from_config(load_config("prescribed", over))
    return sw, sw.kernel_args(np.zeros(0)), 1.3, warm.dataset["state_final"].values.copy()


@functools.cache
def _reference(kind, n, t1):
    _, args, t0, y0 = _start(kind, n)
    return solve_ivp(lambda t, y: K.rhs_kernel(t, y, args), (t0, t0 + t1), y0, method="DOP853",
                     rtol=1e-13, atol=1e-16 if kind == "swimming" else 1e-15).y[:, -1]  # fmt: skip


@functools.cache
def _fixed_step_errors(method, kind, n, h, t1):
    """Max errors after fixed steps h (s) over t1 (s) of the whole state, of the positions and
    angles (m, rad), and of their rates: every step accepted (huge tolerances), max_step = h."""
    sw, args, t0, y0 = _start(kind, n)
    ref = _reference(kind, n, t1)
    end = np.array([t0 + t1])
    out = _call(method, t0, t0 + t1, y0, end, 1e3, np.full(y0.size, 1e6), h, h, 10**6, args)
    assert out.status == Status.OK and out.t == t0 + t1
    n2 = sw.n + 2
    err = abs(out.y - ref)
    return err.max(), err[:n2].max(), err[n2 : 2 * n2].max()


# (method, start, N, t1 (s), steps per t1, state part, slope bounds): dopri5 order 5 in the rates
# (measured 5.5; its positions and angles reach round-off at these steps, its stability bound at
# h = 5e-3 s); rkc order 2 (whole state);
# rosw order 3 (positions and angles) also at N = 60, where h rho = 0.6..5 is far beyond the
# explicit stability bound; ark4 order 4 in positions and angles at N = 21 and N = 100 (rho ~ 3e4
# /s, h rho = 20..300; measured 3.93 and 3.77), in their rates 3.80 at N = 21 but at N = 100, with
# the stiff bending modes unresolved, only the ESDIRK's stage order 2 is guaranteed (measured 2.54).
# ark4 not for the muscle drive: its kinks (the clamps and two branches of alpha(v_c), S 29-31)
_ORDER = [
    ("dopri5", "swimming", 21, 0.1, (60, 120, 240), 2, (4.7, 6.0)),
    ("rkc", "rest", 11, 0.2, (50, 100, 200, 400), 0, (1.8, 2.3)),
    ("rosw", "rest", 21, 0.1, (20, 40, 80, 160), 1, (2.7, 3.5)),
    ("rosw", "rest", 60, 0.1, (20, 40, 80, 160), 1, (2.7, 3.5)),
    ("ark4", "swimming", 21, 0.1, (10, 20, 40, 80, 160), 1, (3.6, 4.4)),
    ("ark4", "swimming", 21, 0.1, (10, 20, 40, 80, 160), 2, (3.6, 4.4)),
    ("ark4", "swimming", 100, 0.1, (10, 20, 40, 80, 160), 1, (3.6, 4.4)),
    ("ark4", "swimming", 100, 0.1, (10, 20, 40, 80, 160), 2, (2.0, 4.4)),
]


@pytest.mark.parametrize(("method", "kind", "n", "t1", "steps", "part", "bounds"), _ORDER)
def test_fixed_step_order_of_convergence(method, kind, n, t1, steps, part, bounds):
    hs = t1 / np.array(steps)
    errs = [_fixed_step_errors(method, kind, n, h, t1)[part] for h in hs]
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert bounds[0] < slope < bounds[1], (slope, errs)


_TIGHT = [
    ("ark4", "prescribed", 21), ("ark4", "prescribed", 84), ("ark4", "control", 21),
    ("ark4", "control", 84), ("rosw", "prescribed", 21), ("rosw", "prescribed", 84),
    pytest.param("ark4", "prescribed", 200, marks=pytest.mark.slow),
    pytest.param("ark4", "control", 200, marks=pytest.mark.slow),
    pytest.param("rosw", "prescribed", 200, marks=pytest.mark.slow),
]  # fmt: skip


@pytest.mark.parametrize(("method", "preset", "n"), _TIGHT)
def test_agrees_with_dopri5_at_tight_tolerance(method, preset, n):
    base = {"simulation.n_links": n, "simulation.t_end": 1.0, "simulation.rtol": 1e-8,
            "simulation.atol": 1e-11, "simulation.stop": "t_end"}  # fmt: skip
    a = simulate(load_config(preset, {**base, "simulation.method": method}))
    b = simulate(load_config(preset, {**base, "simulation.method": "dopri5"}))
    pa, pb = a.dataset.phi.values, b.dataset.phi.values
    assert np.max(abs(pa - pb)) < 1e-5 * np.max(abs(pb))
    assert math.isclose(a.metrics()["swim_speed"], b.metrics()["swim_speed"], rel_tol=1e-5)


@pytest.mark.parametrize("method", ["ark4", "rosw"])
def test_error_control_follows_rtol(method):
    # rosw: order 3 with an order-2 estimate; ark4: order 4 with an order-3 one. The error ~ rtol
    # (to within the global accumulation)
    base = {"simulation.n_links": 21, "simulation.t_end": 1.0}
    ref = simulate(load_config("prescribed", {**base, "simulation.method": "DOP853",
                                              "simulation.rtol": 1e-11, "simulation.atol": 1e-14}))  # fmt: skip
    errs, nfev = [], []
    for rtol in (1e-4, 1e-6):
        r = simulate(load_config("prescribed", {**base, "simulation.method": method,
                                                "simulation.rtol": rtol}))  # fmt: skip
        errs.append(np.max(abs(r.dataset.phi.values - ref.dataset.phi.values)))
        nfev.append(r.nfev)
    assert errs[1] < errs[0] / 20
    assert errs[1] < 100 * 1e-6
    assert nfev[1] > nfev[0]


# the resumable methods stop with BUDGET (resumed by the driver), the others with TOO_MANY_STEPS
_CAP = {"dopri5": Status.BUDGET, "rkc": Status.BUDGET, "rosw": Status.TOO_MANY_STEPS,
        "ark4": Status.TOO_MANY_STEPS}  # fmt: skip


@pytest.mark.parametrize("method", METHODS)
def test_step_cap_ends_the_loop(method):
    sw = Swimmer.from_config(load_config("prescribed"))
    y0 = sw.initial_state()
    out = _call(method, 0.0, 1.0, y0, np.array([1.0]), 1e-6, sw.atol_vector(), 1e-3, 1e-4, 10,
                sw.kernel_args(np.zeros(0)))  # fmt: skip
    assert out.status == _CAP[method]
    assert 0.0 < out.t < 1.0 and out.n_eval == 0
    assert out.n_steps >= 10


@pytest.mark.parametrize("method", ["ark4", "rosw"])
@pytest.mark.parametrize("name", ["prescribed", "control"])
def test_reproduces_golden_metrics_within_tolerance(method, name):
    over = {"simulation.method": method, "simulation.rtol": 1e-6, "simulation.atol": 1e-9}
    got = simulate(load_config(name, over)).metrics()
    assert_within_solver_tolerance(name, got)
