"""The Lattice's collision operators (model/flow.py COLLISIONS): lbmpy's cumulant collision with
the PSM term keeps the configured viscosity and the exact object-force balance of the TRT one."""

import numpy as np
import pytest

lbmpy = pytest.importorskip("lbmpy", reason="the cfd extra (lbmpy) is not installed")

from anguilliform.experiments.cfd_cylinder import cylinder  # noqa: E402
from anguilliform.model.flow import C, Lattice  # noqa: E402

from ._flows import momentum_balance, shear_wave_viscosity  # noqa: E402

TAU = 0.524  # the coarse cylinder's relaxation time: one compiled cumulant kernel for the file


def test_unknown_collision_is_refused_in_one_line():
    with pytest.raises(
        ValueError, match=r"collision = 'bgk': must be one of \('trt', 'cumulant'\)"
    ):
        Lattice(4, 4, TAU, collision="bgk")
    with pytest.raises(ValueError, match=r"solid_collision = 4: must be one of \(1, 2, 3\)"):
        Lattice(4, 4, TAU, solid_collision=4)


def test_solid_collision_2_moves_a_covered_cell_to_the_body_velocity():
    """In a fully covered cell (B = 1) solid collision 2 of the cumulant lattice sets the
    momentum to rho u_b and keeps the density (the equilibrium shifted to the body velocity)."""
    lat = Lattice(8, 8, TAU, (0.03, 0.01), collision="cumulant", solid_collision=2)
    lat.B[4, 4], lat.ub[4, 4] = 1.0, (-0.02, 0.04)
    rho0 = lat.density()[3, 3]
    lat.step()
    f = lat.f[4, 4]  # the covered cell after the step (the kernel pulls, then collides)
    np.testing.assert_allclose(f.sum(), rho0, rtol=1e-12)
    np.testing.assert_allclose(f @ C / f.sum(), [-0.02, 0.04], atol=1e-12)


def test_cumulant_solid_collision_2_keeps_a_covered_stress_and_the_budget_counts_none():
    """lbmpy's solid collision 2 relaxes at the method's first relaxation rate: 1/tau for TRT,
    but 0 (the conserved density's) for the cumulant method, so a lattice covered everywhere
    (B = 1, at rest) keeps a uniform shear stress p exactly, f -> f + f^eq(u_b) - f^eq(u), and
    the interior dissipation is zero (TRT's is the whole 2 rho nu S:S, test_cfd_kernel_keys)."""
    from anguilliform.driver.coupled_budget import interior_dissipation, interior_relaxes
    from anguilliform.model.flow import W

    lat = Lattice(6, 5, TAU, collision="cumulant", solid_collision=2)
    lat.B[...], p = 1.0, 1e-3
    lat.f[...] = W * (1.0 + 9.0 * C[:, 0] * C[:, 1] * p)  # Pi_xy = p, no mass or momentum
    assert not interior_relaxes("cumulant", 2) and interior_relaxes("trt", 2)
    for _ in range(5):
        assert interior_dissipation(lat.f, lat.B, TAU, 2, "cumulant") == 0.0
        lat.step()
        np.testing.assert_allclose(lat.f[1:-1, 1:-1] @ (C[:, 0] * C[:, 1]), p, rtol=1e-9)


def test_cumulant_shear_wave_decays_at_the_configured_viscosity():
    """u = A sin(k y) decays as exp(-nu k^2 t) with nu = (tau - 1/2) / 3."""
    nu = (TAU - 0.5) / 3.0
    lat = Lattice(4, 32, TAU, collision="cumulant")
    assert shear_wave_viscosity(lat) == pytest.approx(nu, rel=0.02)


@pytest.mark.parametrize("solid", [1, 2])
def test_cumulant_body_force_is_the_fluids_momentum_loss(solid):
    """The per-cell object force summed is exactly the momentum the fluid loses in a step, with
    lbmpy's solid collision 1 (Noble & Torczynski's) and 2 (the equilibrium shifted to the body
    velocity)."""
    lat = Lattice(16, 16, TAU, (0.05, 0.0), collision="cumulant", solid_collision=solid)
    lat.B[5:9, 5:9] = 1.0
    lat.B[4, 5:9] = 0.3
    for dp, force in momentum_balance(lat):
        np.testing.assert_allclose(dp, -force, atol=1e-12)


@pytest.mark.slow
def test_cumulant_cylinder_re100_coarse():
    """The coarse cylinder of tests/test_cfd.py, same bands, with the cumulant collision."""
    r = cylinder(diameter=8, speed=0.1, steps=4000, collision="cumulant")
    assert r.periods >= 3
    assert 0.15 < r.strouhal < 0.20
    assert 1.3 < r.drag < 1.8
    assert r.lift_amplitude > 0.1
