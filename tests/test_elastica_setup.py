"""The PyElastica comparison model (benchmarks/elastica_rod.py, bench extra) matches the
`prescribed` swimmer: its parameters are ours, its damping is internal, dissipative and uses the
current strain rate, its fluid force is Taylor's and resists the motion (spec §2, §4, §8, §8b)."""

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("elastica")
sys.path.append(str(Path(__file__).parents[1] / "benchmarks"))
import elastica_rod
from anguilliform import load_config
from anguilliform.model import Swimmer

N = 20


@pytest.fixture(scope="module")
def built():
    sw = Swimmer.from_config(load_config("prescribed", {"simulation.n_links": N}))
    return sw, elastica_rod.build(N, 1e-4, t_end=1.0)


def test_geometry_stiffness_damping_and_masses_are_the_swimmers(built):
    sw, m = built
    rod = m.rod
    assert rod.n_elems == N
    np.testing.assert_allclose(rod.rest_lengths.sum(), sw.config.body.length, rtol=1e-12)
    np.testing.assert_allclose(rod.bend_matrix[0, 0], sw.EI, rtol=1e-12)  # at the joints
    np.testing.assert_allclose(m.delta, sw.delta, rtol=1e-12)
    np.testing.assert_allclose(rod.mass.sum(), sw.mass.sum(), rtol=1e-12)
    # each element's mass split evenly between its nodes
    np.testing.assert_allclose(rod.mass[0], sw.mass[0] / 2, rtol=1e-12)
    a, b = sw.config.body.semi_height, sw.b_link
    j11 = sw.config.body.density * sw.h * np.pi * a * b**3 / 4
    np.testing.assert_allclose(rod.mass_second_moment_of_inertia[0, 0], j11, rtol=1e-12)


def test_damping_couple_is_internal_dissipative_and_from_the_current_rate(built):
    sw, m = built
    rod = m.rod
    rng = np.random.default_rng(3)
    omega = np.zeros((3, N))
    omega[0] = rng.normal(size=N)
    torques = np.zeros((3, N))
    elastica_rod._kelvin_voigt(torques, omega, m.delta, rod.rest_voronoi_lengths)
    couple = sw.delta * np.diff(omega[0]) / sw.h  # (S 13): delta psi-dot / h at each joint
    expected = np.zeros(N)  # +couple on the element before the joint, -couple on the one after
    expected[:-1] += couple
    expected[1:] -= couple
    np.testing.assert_allclose(torques[0], expected, rtol=1e-12, atol=0)
    assert np.abs(torques[1:]).max() == 0  # in-plane bending only (about d1)
    assert abs(torques[0].sum()) < 1e-12 * np.abs(torques).max()  # no net torque
    assert float(torques[0] @ omega[0]) < 0  # it removes energy
    # a rigid rotation (no strain rate) is not damped
    torques[:] = 0
    elastica_rod._kelvin_voigt(torques, np.ones((3, N)), m.delta, rod.rest_voronoi_lengths)
    assert np.abs(torques).max() == 0


def test_taylor_force_is_the_spec_law_and_resists_the_motion(built):
    sw = built[0]
    fl = sw.config.fluid
    a = sw.config.body.semi_height
    tangents = np.zeros((3, N))
    tangents[0] = 1.0
    velocity = np.zeros((3, N + 1))
    velocity[1] = 0.02  # purely normal: F_N only
    velocity[0, 0] = -0.05  # the head node also slides along the body
    node_len = np.full(N + 1, sw.h)
    forces = np.zeros((3, N + 1))
    elastica_rod._taylor(
        forces,
        velocity,
        tangents,
        a,
        fl.density,
        fl.viscosity,
        fl.normal_coefficient,
        fl.tangential_coefficient,
        node_len,
    )
    vn = 0.02
    fn = (
        fl.density * a * fl.normal_coefficient * vn
        + np.sqrt(8 * fl.density * a * fl.viscosity) * np.sqrt(vn)
    ) * vn
    ft = fl.tangential_coefficient * np.sqrt(2 * fl.density * a * fl.viscosity) * np.sqrt(vn)
    np.testing.assert_allclose(forces[1], -fn * sw.h, rtol=1e-12)
    np.testing.assert_allclose(forces[0, 0], ft * 0.05 * sw.h, rtol=1e-12)
    assert float(np.sum(forces * velocity)) < 0
