"""Chain mechanics against physics (spec §2-§4, §8, §8b)."""

import numpy as np
import pytest

from anguilliform import Swimmer, load_config, simulate
from anguilliform.analysis.waves import wave_analysis

from .helpers import bent_spinning_state


def _run_free(free_chain, **over):
    cfg = free_chain(**{"simulation.n_links": 8, "simulation.t_end": 1.0, **over})
    sw = Swimmer.from_config(cfg)
    y0 = bent_spinning_state(sw)
    return sw, simulate(cfg, initial_state=y0).dataset


def test_momentum_conserved_without_fluid_damping_drive(free_chain):
    _, ds = _run_free(free_chain)
    p = np.hypot(ds.momentum_x, ds.momentum_y).values
    assert p[0] > 1e-6  # the state really moves
    for var in ("momentum_x", "momentum_y"):
        v = ds[var].values
        assert np.max(abs(v - v[0])) < 1e-9 * p[0]
    lz = ds.angular_momentum.values
    assert abs(lz[0]) > 1e-8
    assert np.max(abs(lz - lz[0])) < 1e-9 * abs(lz[0])


def test_energy_error_shrinks_with_rtol(free_chain):
    errs = []
    for rtol in (1e-6, 1e-9):
        _, ds = _run_free(
            free_chain,
            **{
                "simulation.rtol": rtol,
                "simulation.atol": rtol * 1e-3,
                "simulation.method": "RK45",
            },
        )
        e = (ds.kinetic_energy + ds.elastic_energy).values
        errs.append(np.max(abs(e - e[0])) / e[0])
    assert errs[1] < errs[0] / 30
    assert errs[1] < 1e-7


@pytest.mark.parametrize("fluid", [False, True])
def test_energy_never_increases_with_damping(free_chain, fluid):
    _, ds = _run_free(
        free_chain,
        **{
            "body.damping": 50.0,
            "fluid.enabled": fluid,
            "simulation.rtol": 1e-10,
            "simulation.atol": 1e-13,
        },
    )
    e = (ds.kinetic_energy + ds.elastic_energy).values
    assert e[-1] < 0.9 * e[0]  # it really dissipates
    assert np.all(np.diff(e) <= 1e-9 * e[0])


def _joint_mismatch(ds, h):
    x, y, phi = ds.x.values, ds.y.values, ds.phi.values
    ex = x[:, :-1] + 0.5 * h * np.cos(phi[:, :-1]) - (x[:, 1:] - 0.5 * h * np.cos(phi[:, 1:]))
    ey = y[:, :-1] + 0.5 * h * np.sin(phi[:, :-1]) - (y[:, 1:] - 0.5 * h * np.sin(phi[:, 1:]))
    return np.max(np.hypot(ex, ey))


def test_inextensibility_exact_while_swimming():
    cfg = load_config("prescribed", {"simulation.t_end": 2.0})
    ds = simulate(cfg).dataset
    assert abs(ds.com_x[-1] - ds.com_x[0]) > 0.01  # it swims
    assert _joint_mismatch(ds, cfg.body.length / cfg.simulation.n_links) < 1e-12


def _free_free_mode_frequency(n_links, width=0.002):
    """First free-free bending frequency of an untapered rod, measured from a sinusoid fit (rad/s).

    The rod is slender (a = b0 = ``width``) so that the section's rotary inertia, which the chain
    keeps and Euler-Bernoulli theory drops, shifts the frequency by only ~(b/l)^2 ~ 1e-4.
    """
    from scipy.optimize import curve_fit

    beta_l = 4.730040744862704
    over = {"body.taper": 0.0, "body.semi_height": width, "body.head_half_width": width}
    b = load_config("prescribed", over).body
    length = b.length
    area = np.pi * b.semi_height * b.head_half_width
    ei = b.young_modulus * np.pi * b.semi_height * b.head_half_width**3 / 4
    omega = beta_l**2 * np.sqrt(ei / (b.density * area * length**4))
    period = 2 * np.pi / omega
    t_end = 2.25 * period
    cfg = load_config(
        "prescribed",
        {
            **over,
            "simulation.n_links": n_links,
            "simulation.t_end": t_end,
            "simulation.method": "DOP853",
            "simulation.rtol": 1e-10,
            "simulation.atol": 1e-13,
            "simulation.output_interval": period / 200,
            "drive.frequency": 1.0 / t_end,
            "drive.amplitude": 0.0,
            "body.damping": 0.0,
            "fluid.enabled": False,
        },
    )
    sw = Swimmer.from_config(cfg)
    beta = beta_l / length
    sigma = (np.cosh(beta_l) - np.cos(beta_l)) / (np.sinh(beta_l) - np.sin(beta_l))
    w = lambda s: (
        np.cosh(beta * s) + np.cos(beta * s) - sigma * (np.sinh(beta * s) + np.sin(beta * s))
    )
    dw = lambda s: (
        beta
        * (np.sinh(beta * s) - np.sin(beta * s) - sigma * (np.cosh(beta * s) + np.cos(beta * s)))
    )
    eps = 1e-3 * length / 2
    y0 = sw.initial_state()
    y0[1] = eps * w(sw.s_link[0])
    y0[2 : sw.n + 2] = np.arctan(eps * dw(sw.s_link))
    ds = simulate(cfg, initial_state=y0).dataset
    sig = (ds.y[:, -1] - ds.com_y).values
    t = ds.time.values
    model = lambda t, a, om, ph, c: a * np.cos(om * t + ph) + c
    popt, _ = curve_fit(model, t, sig, p0=[sig[0], omega, 0.0, 0.0])
    return abs(popt[1]), omega


@pytest.mark.slow  # 11 s: a long free vibration
def test_euler_bernoulli_first_free_free_mode():
    m21, om = _free_free_mode_frequency(21)
    m84, _ = _free_free_mode_frequency(84)
    assert abs(m84 - om) / om < 0.02
    assert abs(m84 - om) < abs(m21 - om)


def test_constant_preferred_curvature_settles_into_arc():
    kappa0 = 10.0  # 1/m
    cfg = load_config(
        "prescribed",
        {
            "simulation.n_links": 10,
            "simulation.t_end": 3.0,
            "simulation.method": "Radau",
            "simulation.rtol": 1e-8,
            "simulation.atol": 1e-11,
            "fluid.enabled": False,
            "drive.amplitude": 0.0,
            "drive.offset": kappa0,
            "body.young_modulus": 1e5,
            "body.damping": 1.2e4,
        },
    )
    ds = simulate(cfg).dataset
    h = cfg.body.length / cfg.simulation.n_links
    psi = ds.joint_angle.values[-1]
    assert np.allclose(psi / h, kappa0, rtol=1e-4)
    x, y = ds.x.values[-1], ds.y.values[-1]
    # midpoints of an arc of equal joint angles lie on a circle: fit its centre, check the radii
    a = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    cx, cy, _c = np.linalg.lstsq(a, x**2 + y**2, rcond=None)[0]
    r = np.hypot(x - cx, y - cy)
    assert np.ptp(r) < 1e-6 * r.mean()
    expected = 0.5 * h / np.sin(0.5 * h * kappa0) * np.cos(0.5 * h * kappa0)
    assert r.mean() == pytest.approx(expected, rel=1e-4)


def test_wave_travels_to_tail_and_body_swims_head_first():
    cfg = load_config("prescribed", {"simulation.t_end": 3.0})
    res = simulate(cfg)
    ds = res.dataset
    w = wave_analysis(ds, cfg)
    assert w["curvature_wave_speed"] > 0.3  # +s: head -> tail
    # head at x = 0, tail along +x: head first means moving to -x
    assert ds.com_x.values[-1] < ds.com_x.values[0] - 0.02 * cfg.body.length
    assert res.metrics()["swim_speed"] > 0.05


def test_mirrored_drive_mirrors_trajectory():
    base = {"simulation.t_end": 2.0}
    a = simulate(load_config("prescribed", base)).dataset
    b = simulate(load_config("prescribed", {**base, "drive.amplitude": -16.0})).dataset
    assert np.max(abs(a.com_y.values)) > 1e-4
    np.testing.assert_allclose(b.x.values, a.x.values, atol=1e-10)
    np.testing.assert_allclose(b.y.values, -a.y.values, atol=1e-10)


@pytest.mark.slow  # 14 s: four resolutions
def test_prescribed_speed_converges_with_n():
    speeds = []
    for n in (21, 42, 84):
        cfg = load_config(
            "prescribed",
            {
                "simulation.n_links": n,
                "simulation.t_end": 2.0,
                "simulation.rtol": 1e-8,
                "simulation.atol": 1e-11,
            },
        )
        speeds.append(simulate(cfg).metrics()["swim_speed"])
    d1, d2 = abs(speeds[1] - speeds[0]), abs(speeds[2] - speeds[1])
    assert d2 < d1
    assert d2 < 0.01 * speeds[2]


def test_deterministic():
    cfg = load_config("prescribed", {"simulation.t_end": 1.0})
    a = simulate(cfg).dataset
    b = simulate(cfg).dataset
    for v in a.data_vars:
        np.testing.assert_array_equal(a[v].values, b[v].values)
