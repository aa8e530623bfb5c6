"""A new force term is found everywhere from its one module and one registration: in the
compiled rhs (against a hand computation), in the dataset (its variables) and in the budgets."""

from collections import namedtuple

import numpy as np
import pytest
from numba import njit

from anguilliform import Swimmer, load_config
from anguilliform.analysis.reactive import budgets
from anguilliform.driver import build_dataset
from anguilliform.model import rhs
from anguilliform.model.state import mechanics_offsets
from anguilliform.numerics.reference import reference_rhs

from . import toy_current as toy

# a straight, untapered body without water or drive: only the current acts
OVER = {"simulation.n_links": 8, "body.taper": 0.0, "fluid.enabled": False, "drive.amplitude": 0.0}


@pytest.fixture
def registered(monkeypatch):
    """The toy term registered (for this test only) and an uncached rhs compiled with it."""
    registry = (*rhs.REGISTRY, toy.CURRENT_DRAG)
    monkeypatch.setattr(rhs, "REGISTRY", registry)
    monkeypatch.setattr(rhs, "Terms", namedtuple("Terms", [t.name for t in registry]))
    return njit(error_model="numpy")(rhs.rhs_kernel.py_func)


def test_toy_term_in_the_rhs(registered):
    cfg = load_config("prescribed", OVER)
    sw = Swimmer.from_config(cfg)
    p = rhs.build_params(sw, np.zeros(0))
    assert p.terms.current == toy.build(sw)
    y = sw.initial_state()  # straight, at rest: every link feels c h U, no joint force
    dy = registered(0.0, y, p)
    _, ivx1, ivy1, iom, end = mechanics_offsets(sw.n)
    c, (ux, uy) = toy.C_DRAG, toy.CURRENT
    assert dy[ivx1] == pytest.approx(c * sw.h * ux / sw.mass[0], rel=1e-12)
    assert dy[ivy1] == pytest.approx(c * sw.h * uy / sw.mass[0], rel=1e-12)
    assert np.allclose(dy[iom:end], 0.0, atol=1e-9)


def test_toy_term_in_the_dataset_and_budgets(registered):
    cfg = load_config("prescribed", OVER)
    sw = Swimmer.from_config(cfg)
    rng = np.random.default_rng(3)
    T = np.linspace(0.0, 0.1, 5)
    Y = np.zeros((sw.n_state, T.size))
    phi, ivx1, ivy1, iom, end = mechanics_offsets(sw.n)
    Y[phi:ivx1] = np.cumsum(rng.normal(0, 0.2, (sw.n, T.size)), axis=0)
    Y[ivx1], Y[ivy1] = rng.normal(0, 0.1, (2, T.size))
    Y[iom:end] = rng.normal(0, 1.0, (sw.n, T.size))
    ds = build_dataset(sw, T, Y, {})
    # hand computation from the dataset's own midpoint velocities
    c, (ux, uy) = toy.C_DRAG, toy.CURRENT
    fx = -c * sw.h * (ds["vx"].values - ux)
    fy = -c * sw.h * (ds["vy"].values - uy)
    assert np.allclose(ds["current_force_x"].values, fx.sum(1), rtol=1e-13, atol=0)
    assert np.allclose(ds["current_force_y"].values, fy.sum(1), rtol=1e-13, atol=0)
    b = budgets(ds, cfg)
    power = (fx * ds["vx"].values + fy * ds["vy"].values).sum(1)
    assert np.allclose(b["current_power"], power, rtol=1e-13, atol=1e-300)


def test_toy_term_against_the_reference(registered, monkeypatch):
    # the reference evaluates the registered terms it does not write itself by their own laws:
    # the compiled rhs with the toy term equals the dense Lagrange reference at a random state,
    # with water and muscles, and the toy's drag is in the reference (it differs without it)
    cfg = load_config("control_combined", {"simulation.n_links": 9})
    sw = Swimmer.from_config(cfg)
    rng = np.random.default_rng(5)
    y = sw.initial_state()
    phi, ivx1, ivy1, iom, end = mechanics_offsets(sw.n)
    y[phi:ivx1] = np.cumsum(rng.normal(0, 0.3, sw.n))
    y[ivx1], y[ivy1] = rng.normal(0, 0.1, 2)
    y[iom:end] = rng.normal(0, 2.0, sw.n)
    stim = rng.integers(0, 2, 2 * sw.n_act).astype(float)
    fast = registered(0.3, y, rhs.build_params(sw, stim))
    ref = reference_rhs(sw, stim)(0.3, y)
    scale = np.abs(ref).max()
    np.testing.assert_allclose(fast, ref, rtol=1e-9, atol=1e-11 * scale)
    default = rhs.REGISTRY[:-1]  # the reference without the toy term
    monkeypatch.setattr(rhs, "REGISTRY", default)
    monkeypatch.setattr(rhs, "Terms", namedtuple("Terms", [t.name for t in default]))
    without = reference_rhs(sw, stim)(0.3, y)
    assert np.abs(without[ivx1:end] - ref[ivx1:end]).max() > 1e-6 * scale
