"""The coupled run's lattice kernel and sub-iteration keys (fluid.collision, fluid.solid_collision,
fluid.coupling_tolerance): validated in one line, passed to the run's lattice, kept by restarts;
the tolerance's stopping rule (docs/fluid.md, "Grid convergence of the coupled swimmer")."""

import numpy as np
import pytest

from anguilliform.config import ConfigError, load_config
from anguilliform.driver.coupled import relative_change

from ._flows import COARSE as COARSE_FLOW

COARSE = {**COARSE_FLOW, "drive.kind": "prescribed"}


@pytest.mark.parametrize(
    ("key", "value", "allowed"),
    [
        ("fluid.collision", "mrt", "'trt' or 'cumulant'"),
        ("fluid.solid_collision", 4, "1, 2 or 3"),
        ("fluid.coupling_tolerance", -0.1, "greater than or equal to 0"),
    ],
)
def test_bad_kernel_keys_are_refused_naming_key_value_and_allowed(key, value, allowed):
    with pytest.raises(ConfigError) as info:
        load_config("control", {**COARSE, key: value})
    msg = str(info.value)
    assert "\n" not in msg and f"{key} = {value!r}" in msg and allowed in msg


def test_the_defaults_are_trt_solid_collision_2_and_fixed_passes():
    f = load_config("control", COARSE).fluid
    assert (f.collision, f.solid_collision, f.coupling_tolerance) == ("trt", 2, 0.0)


def test_relative_change_is_per_component_and_exact():
    a_old = np.array([[1.0, -2.0], [0.0, 0.0], [10.0, 0.0]])
    a_new = np.array([[1.0, -2.2], [0.0, 0.0], [10.0, 0.5]])
    # x: 0.2 / 2.2; y: both zero -> 0; angular: 0.5 / 10
    assert relative_change(a_new, a_old) == pytest.approx(0.2 / 2.2, rel=1e-15)
    assert relative_change(a_old, a_old) == 0.0
    assert relative_change(np.zeros((3, 2)), a_old) == np.inf


TAU = 0.515  # the coupled runs' relaxation time (lattice_viscosity 0.005): their compiled kernels


def _uniform_stress(lat, p):
    """Every cell at rest, density 1, with the non-equilibrium shear stress Pi_xy = p (lattice
    units): f_q = w_q (1 + 9 c_x c_y p), which adds no mass or momentum."""
    from anguilliform.model.flow import C, W

    lat.f[...] = W * (1.0 + 9.0 * C[:, 0] * C[:, 1] * p)


def _stress(lat):
    from anguilliform.model.flow import C

    f = lat.f[1:-1, 1:-1]
    return f @ (C[:, 0] * C[:, 1])  # Pi_xy, the equilibrium's rho u_x u_y is 0 at rest


@pytest.mark.parametrize(("solid", "kept"), [(1, True), (2, False)])
def test_covered_cells_keep_or_relax_their_stress_and_the_budget_counts_each_right(solid, kept):
    """A lattice covered everywhere (B = 1, body at rest) holding a uniform shear stress p:
    lbmpy's solid collision 1 reflects the populations, f_q -> f_-q, and keeps the stress
    exactly, step after step (nothing is dissipated: the budget counts none of it); solid
    collision 2 relaxes it as the fluid would, by (1 - 1/tau) per step, and the budget counts
    its 2 rho nu S:S as the interior's dissipation, none as the water's (docs/fluid.md,
    "Budgets")."""
    from anguilliform.driver.coupled_budget import (
        fluid_dissipation,
        interior_dissipation,
        pulled,
        viscous_dissipation,
    )
    from anguilliform.model.flow import Lattice

    lat = Lattice(6, 5, TAU, solid_collision=solid)
    lat.B[...] = 1.0
    p = 1e-3
    _uniform_stress(lat, p)
    for n in range(1, 21):
        whole = viscous_dissipation(pulled(lat.f), TAU)
        assert whole > 0.0 and fluid_dissipation(lat.f, lat.B, TAU) == 0.0
        assert interior_dissipation(lat.f, lat.B, TAU, solid) == (0.0 if kept else whole)
        lat.step()
        want = p if kept else p * (1.0 - 1.0 / TAU) ** n
        np.testing.assert_allclose(_stress(lat), want, rtol=1e-9, atol=1e-18)
        np.testing.assert_allclose(lat.density(), 1.0, rtol=0, atol=1e-14)


def test_a_sheared_interior_dissipates_the_work_that_holds_it_with_solid_collision_2():
    """Covered everywhere (B = 1) with the body's velocity a steady shear u_b = U sin(2 pi y /
    n): once the start's oscillation has decayed (500 steps), the water stays on u_b (its kinetic
    energy constant), and the work the body's cells do on it each step, -sum F . u_b, is all
    dissipated by the solid collision's relaxation: it equals the interior dissipation
    sum B 2 rho nu S:S to 1e-3 (measured 1.0e-4 at n = 32, 2.6e-5 at 64: second order). With
    the water's share 1 - B alone (zero here) the budget would miss it all: in the coupled runs
    a share of W that grows with the grid (docs/fluid.md)."""
    from anguilliform.driver.coupled_budget import interior_dissipation
    from anguilliform.model.flow import C, Lattice

    n = 32
    lat = Lattice(4, n, TAU, solid_collision=2)
    y = np.arange(n + 2) - 0.5
    u = np.zeros((6, n + 2, 2))
    u[..., 0] = 1e-3 * np.sin(2 * np.pi * y / n)[None, :]
    lat.set_equilibrium(np.ones((6, n + 2)), u)
    lat.B[...], lat.ub[...] = 1.0, u
    for _ in range(500):
        lat.step()
    for _ in range(5):
        dissipated = interior_dissipation(lat.f, lat.B, TAU, 2)
        lat.step()
        work = -float(np.sum(lat.F[1:-1, 1:-1] * lat.ub[1:-1, 1:-1]))
        assert dissipated > 0.0 and work == pytest.approx(dissipated, rel=1e-3)
        np.testing.assert_allclose(lat.f[1:-1, 1:-1] @ C, u[1:-1, 1:-1], rtol=0, atol=1e-9)


def test_in_the_water_the_budget_counts_the_whole_dissipation():
    """B = 0: the fluid share is 1, fluid_dissipation is the unweighted stress sum, and the TRT
    collision relaxes the uniform shear stress by (1 - 1/tau) per step (its symmetric rate)."""
    from anguilliform.driver.coupled_budget import fluid_dissipation, pulled, viscous_dissipation
    from anguilliform.model.flow import Lattice

    lat = Lattice(6, 5, TAU)
    _uniform_stress(lat, 1e-3)
    d = fluid_dissipation(lat.f, lat.B, TAU)
    assert d > 0.0 and d == viscous_dissipation(pulled(lat.f), TAU)
    lat.step()
    np.testing.assert_allclose(_stress(lat), 1e-3 * (1.0 - 1.0 / TAU), rtol=1e-9)


def _run(steps, **over):
    from anguilliform.driver.coupled import CoupledRun

    run = CoupledRun(load_config("control", {**COARSE, **over}))
    passes, changes = [], []
    for _ in range(steps):
        run.step()
        passes.append(run.passes)
        changes.append(run.rel_change)
    return run, np.array(passes), np.array(changes)


def test_the_coupling_tolerance_stops_the_passes_and_zero_keeps_the_fixed_count():
    """32 cells, 30 flow steps from rest. Tolerance 0 (the default) and 1e-12 (never met) take
    coupling_iterations = 6 passes in every step and the same states bit for bit; tolerance 0.1
    stops a step at the first pass whose change of the acceleration iterate is at most 0.1 of
    the acceleration (so every step that stopped early met it), 3-4 passes on average here."""
    base, p0, _ = _run(30)
    tiny, p1, _ = _run(30, **{"fluid.coupling_tolerance": 1e-12})
    assert (p0 == 6).all() and (p1 == 6).all()
    np.testing.assert_array_equal(base.y, tiny.y)
    np.testing.assert_array_equal(base.lat.f, tiny.lat.f)
    _, p, c = _run(30, **{"fluid.coupling_tolerance": 0.1})
    early = p < 6
    assert early.sum() >= 10 and p.mean() < 5
    assert (c[early] <= 0.1).all() and (p >= 1).all()


def test_a_restart_must_keep_the_lattices_kernel(tmp_path):
    """A result run with solid collision 2 (the default) restarts with it (its engine named in
    the file), and is refused in one line by a configuration with another kernel."""
    from anguilliform import open_result
    from anguilliform.driver.coupled import flow_grid
    from anguilliform.driver.coupled_run import simulate_navier_stokes

    sc2 = load_config("control", {**COARSE, "fluid.solid_collision": 2})
    dt = flow_grid(sc2).dt
    simulate_navier_stokes(sc2, t_end=3 * dt, output=tmp_path / "a.nc", handle_signals=False)
    first = open_result(tmp_path / "a.nc")
    assert first.dataset.attrs["fluid_engine"].endswith("(solid collision 2)")
    assert first.dataset.attrs["flow_solid_collision"] == 2
    again = simulate_navier_stokes(sc2, t_end=5 * dt, initial=first, handle_signals=False)
    assert again.dataset.attrs["flow_steps"] == 5
    sc1 = load_config("control", {**COARSE, "fluid.solid_collision": 1})
    with pytest.raises(ValueError, match=r"^initial: the result's lattice ran .*keep both$"):
        simulate_navier_stokes(sc1, t_end=5 * dt, initial=first, handle_signals=False)
