"""Numerics against independent implementations: the compiled rhs against the numpy reference at
random states and one compiled DOPRI5 step against scipy's RK45 (the integrators' suite:
tests/test_integrators.py)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from anguilliform import Swimmer, load_config
from anguilliform.numerics.integrate import Options, Status, dopri5
from anguilliform.numerics.reference import reference_rhs


def _random_state(sw, rng):
    """A bent, moving state with muscle states inside their physical bounds."""
    lay = sw.layout
    y = np.zeros(lay.size)
    y[0:2] = rng.normal(0, 0.05, 2)
    y[lay.block("phi")] = np.cumsum(rng.normal(0, 0.3, sw.n))
    y[lay.block("vx1")] = rng.normal(0, 0.1)
    y[lay.block("vy1")] = rng.normal(0, 0.1)
    y[lay.block("omega")] = rng.normal(0, 2.0, sw.n)
    if sw.n_act:
        y[lay.block("calcium_free")] = rng.uniform(0, 1, 2 * sw.n_act)
        y[lay.block("calcium_bound")] = rng.uniform(0, 1, 2 * sw.n_act)
        y[lay.block("stress")] = rng.uniform(0, 1, 2 * sw.n_act) * sw.muscle.P0
    return y


SWIMMERS = {
    name: Swimmer.from_config(load_config(preset, over))
    for name, (preset, over) in {
        "prescribed": ("prescribed", {"simulation.n_links": 13}),
        "control": ("control", {"simulation.n_links": 17}),
        "no_damping": ("no_damping", {"simulation.n_links": 9, "body.damping_target": "absolute"}),
        # damping on the links' absolute rates, with damping
        "control_absolute": (
            "control",
            {"simulation.n_links": 11, "body.damping_target": "absolute"},
        ),
        # reactive and resistive fluid with muscles
        "control_combined": ("control_combined", {"simulation.n_links": 11}),
        # the CPG's rates and stimulus: in the reference by its kernel's own law
        "cpg": ("cpg", {"simulation.n_links": 11}),
    }.items()
}


@settings(max_examples=30, deadline=None)
@given(
    name=st.sampled_from(sorted(SWIMMERS)),
    seed=st.integers(0, 2**32 - 1),
    t=st.floats(0.0, 10.0),
)
def test_compiled_rhs_equals_numpy_reference(name, seed, t):
    sw = SWIMMERS[name]
    rng = np.random.default_rng(seed)
    y = _random_state(sw, rng)
    stim = rng.integers(0, 2, 2 * sw.n_act).astype(float)
    fast = sw.rhs_segment(stim)(t, y)
    ref = reference_rhs(sw, stim)(t, y)
    scale = np.abs(ref).max() + 1e-300
    np.testing.assert_allclose(fast, ref, rtol=1e-9, atol=1e-11 * scale)


@pytest.mark.parametrize("name", ["prescribed", "control"])
def test_one_dopri5_step_equals_scipy_rk45(name):
    from scipy.integrate import RK45

    sw = SWIMMERS[name]
    y0 = _random_state(sw, np.random.default_rng(1))
    stim = np.ones(2 * sw.n_act)
    fun = sw.rhs_segment(stim)
    h, rtol = 2.0**-13, 0.5  # exact in binary; loose tolerance: both accept the first step as given
    atol = np.full(y0.size, 1.0)
    ref = RK45(fun, 0.25, y0, t_bound=0.25 + h, first_step=h, rtol=rtol, atol=atol)
    ref.step()
    assert ref.t == pytest.approx(0.25 + h, abs=1e-15)
    out = dopri5(0.25, 0.25 + h, y0, np.array([0.25 + h]), Options(rtol, atol, h, np.inf, 10),
                 np.zeros(0), sw.kernel_args(stim))  # fmt: skip
    assert out.status == Status.OK and out.n_steps == 1 and out.n_eval == 1 and out.t == 0.25 + h
    assert out.nfev == 7  # one step: six stages + the FSAL stage
    np.testing.assert_allclose(out.y, ref.y, rtol=1e-12, atol=1e-12 * np.abs(ref.y).max())
    np.testing.assert_allclose(out.Y[:, 0], ref.y, rtol=1e-12, atol=1e-12 * np.abs(ref.y).max())


def test_kernel_parameters_refuse_a_stimulus_of_the_wrong_length():
    """The CPG term writes 2 n_act stimulus entries: a shorter array would be written past."""
    sw = SWIMMERS["control"]
    with pytest.raises(ValueError, match=rf"stim has shape \(0,\): expected \({2 * sw.n_act},\)"):
        sw.kernel_args(np.zeros(0))
    assert sw.kernel_args(np.zeros(2 * sw.n_act)).stim.shape == (2 * sw.n_act,)
