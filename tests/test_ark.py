"""The compiled IMEX integrator 'ark4' (ARK4(3)6L[2]SA): its tables' order conditions,
its dense output, the CPG drive and the terms outside its split. Its order of convergence,
agreement with dopri5, error control, step cap and golden metrics: tests/test_integrators.py."""

import functools
import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from anguilliform import Swimmer, load_config, simulate
from anguilliform.model import rhs as K
from anguilliform.numerics import ark
from anguilliform.numerics import integrate as I


def _tables():
    ae = ark._AE
    ai = ark._AI + np.diag(np.r_[0.0, np.full(5, ark._GAMMA)])  # ESDIRK: explicit first stage
    return ae, ai


def test_tables_satisfy_the_additive_order_conditions():
    # order 4 of the pair (Kennedy & Carpenter 2003, §2: with shared b and c the coupling conditions
    # are the classical ones with either table at each node), order 3 of the embedding
    ae, ai = _tables()
    b, bh, c = ark._B, ark._BHAT, ark._C
    for a in (ae, ai):
        assert np.allclose(a.sum(axis=1), c, atol=1e-14)
    assert np.allclose(ai[-1], b, atol=1e-15)  # stiffly accurate
    for w, order in ((b, 4), (bh, 3)):
        assert math.isclose(w.sum(), 1.0, abs_tol=1e-14)
        assert math.isclose(w @ c, 1 / 2, abs_tol=1e-14)
        assert math.isclose(w @ c**2, 1 / 3, abs_tol=1e-14)
        for a in (ae, ai):
            assert math.isclose(w @ a @ c, 1 / 6, abs_tol=1e-13)
        if order == 4:
            assert math.isclose(w @ c**3, 1 / 4, abs_tol=1e-14)
            for a in (ae, ai):
                assert math.isclose((w * c) @ a @ c, 1 / 8, abs_tol=1e-13)
                assert math.isclose(w @ a @ c**2, 1 / 12, abs_tol=1e-13)
            for a1, a2 in itertools.product((ae, ai), repeat=2):
                assert math.isclose(w @ a1 @ a2 @ c, 1 / 24, abs_tol=1e-13)
    # a real embedding, not the method itself
    assert np.max(abs(b - bh)) > 1e-3


@functools.cache
def _swimming_start(n, t0=1.3, t1=0.1):
    """A swimming state at t0 and the reference state at t0 + t1 (DOP853, rtol 1e-13)."""
    # fluid off: Taylor's drag has kinks (|v| terms, spec §8b) that cap any method's fixed-step
    # order whenever a link's normal velocity changes sign; started from a swimming state, so the
    # stiff modes sit on their slow manifold (no initial layer)
    over = {"simulation.n_links": n, "fluid.enabled": False}
    warm = simulate(
        load_config("prescribed", {**over, "simulation.t_end": t0, "simulation.stop": "t_end"})
    )
    sw = Swimmer.from_config(load_config("prescribed", over))
    y0 = warm.dataset["state_final"].values.copy()
    args = sw.kernel_args(np.zeros(0))
    ref = solve_ivp(
        lambda t, y: K.rhs_kernel(t, y, args),
        (t0, t0 + t1),
        y0,
        method="DOP853",
        rtol=1e-13,
        atol=1e-16,
    ).y[:, -1]
    return sw, args, y0, ref


def test_dense_output_between_steps_converges_with_the_steps():
    # fixed steps h, samples in the middle of every step: cubic Hermite on (y_n, f_n, y_n+1, f_n+1)
    # has an interpolation error O(h^4), the method's own O(h^4) too; halving h must divide the
    # sample error by ~16 (a linear interpolant: 4, quadratic: 8)
    sw, args, y0, _ = _swimming_start(21)
    t0, t1 = 1.3, 1.4
    n2 = sw.n + 2
    errs = []
    for k in (20, 40):
        h = (t1 - t0) / k
        mid = t0 + h * (np.arange(k) + 0.5)
        ref = solve_ivp(lambda t, y: K.rhs_kernel(t, y, args), (t0, t1), y0, method="DOP853",
                        t_eval=mid, rtol=1e-13, atol=1e-16).y  # fmt: skip
        opts = I.Options(1e3, np.full(y0.size, 1e6), h, h, 10**6)
        out = I.ark4(t0, t1, y0, mid, opts, np.zeros(0), args)
        assert out.status == I.Status.OK
        errs.append(np.max(abs(out.Y[:n2] - ref[:n2])))
    assert errs[0] / errs[1] > 10, errs  # measured 14.1 (and 15.1 from 40 to 80 steps)


def test_ark4_with_cpg_drive_converges_to_dopri5():
    # the CPG's stimulus switches with the oscillator phases, inside steps (docs/cpg.md): at such a
    # jump an embedded estimate underestimates the error, more so for this pair's weights than for
    # dopri5's (errors against DOP853 at rtol 1e-10: 1.3e-4 rad at rtol 1e-6, dopri5 3e-5; at
    # 1e-8: 1.2e-6 and 4.9e-7). It converges with rtol to the same trajectory
    base = {"simulation.t_end": 2.0, "simulation.stop": "t_end", "simulation.rtol": 1e-8}
    ref = simulate(load_config("cpg_feedback", {**base, "simulation.method": "dopri5"}))
    errs = []
    for rtol in (1e-6, 1e-8):
        r = simulate(
            load_config(
                "cpg_feedback", {**base, "simulation.method": "ark4", "simulation.rtol": rtol}
            )
        )
        errs.append(np.max(abs(r.dataset.phi.values - ref.dataset.phi.values)))
    assert errs[1] < 1e-5
    assert errs[1] < errs[0] / 20


@pytest.mark.parametrize("preset", ["no_damping", "control_combined", "reactive_prescribed"])
def test_ark4_agrees_with_dopri5_beyond_the_split(preset):
    # terms T does not hold: an undamped body (oscillatory stiff modes, which an L-stable method
    # would damp if it did not resolve them) and Lighthill's added mass (docs/fluid.md), explicit
    base = {
        "simulation.t_end": 1.0,
        "simulation.stop": "t_end",
        "simulation.rtol": 1e-8,
        "simulation.atol": 1e-11,
    }
    a = simulate(load_config(preset, {**base, "simulation.method": "ark4"}))
    b = simulate(load_config(preset, {**base, "simulation.method": "dopri5"}))
    pa, pb = a.dataset.phi.values, b.dataset.phi.values
    assert np.max(abs(pa - pb)) < 1e-5 * np.max(abs(pb))
    assert math.isclose(a.metrics()["swim_speed"], b.metrics()["swim_speed"], rel_tol=1e-5)
