"""Lighthill's reactive (added-mass) fluid against its own theory (docs/fluid.md, (R 1-9))."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from anguilliform import Swimmer, load_config, simulate
from anguilliform.analysis.reactive import budgets
from anguilliform.model import chain
from anguilliform.model import fluid as K
from anguilliform.numerics.reference import reference_rhs

L = 0.21


def _random_state(sw, rng):
    n = sw.n
    y = sw.initial_state()
    y[: 2 * n + 4] = 0.3 * rng.standard_normal(2 * n + 4)
    if sw.n_act:
        m = 2 * sw.n_act
        y[2 * n + 4 :] = np.abs(0.3 * rng.standard_normal(3 * m))
        y[2 * n + 4 + 2 * m :] *= 1e4  # stress (Pa)
    return y


@pytest.mark.parametrize("model", ["resistive", "reactive", "combined"])
@pytest.mark.parametrize("preset", ["prescribed", "control"])
def test_kernel_agrees_with_dense_lagrange_on_random_states(preset, model):
    """O(N) Newton-Euler with Kirchhoff link forces (R 5-7) vs the dense Lagrange form of T_w (R 3)."""
    sw = Swimmer.from_config(load_config(preset, {"fluid.model": model}))
    rng = np.random.default_rng(3)
    n = sw.n
    acc = slice(n + 2, 2 * n + 4)
    for _ in range(3):
        y = _random_state(sw, rng)
        stim = (rng.random(2 * sw.n_act) > 0.5).astype(float)
        a = sw.rhs_segment(stim)(0.3, y)
        b = reference_rhs(sw, stim)(0.3, y)
        assert np.max(abs(a[acc] - b[acc])) < 1e-12 * np.max(abs(b[acc]))
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-12 * np.max(abs(b)))


@pytest.mark.parametrize("preset", ["prescribed", "control"])
def test_combined_without_added_mass_is_resistive(preset):
    over = {"simulation.t_end": 2.0, "simulation.stop": "t_end"}
    a = simulate(load_config(preset, over)).metrics()
    b = simulate(
        load_config(
            preset, {**over, "fluid.model": "combined", "fluid.added_mass_coefficient": 0.0}
        )
    ).metrics()
    for k, v in a.items():
        if isinstance(v, float) and k != "wall_time_s":
            assert b[k] == pytest.approx(v, rel=1e-10, abs=1e-14), k


@pytest.mark.parametrize("ca", [0.0, 1.0, 2.5])
def test_rigid_body_pushed_sideways_has_added_mass(ca):
    """A straight untapered body at rest, a known force per unit length f: lateral acceleration
    f / (rho A + C_a rho_f pi a^2), axial f / (rho A) (no added mass along the body), no rotation."""
    cfg = load_config(
        "prescribed",
        {"body.taper": 0.0, "fluid.model": "reactive", "fluid.added_mass_coefficient": ca},
    )
    sw = Swimmer.from_config(cfg)
    n, h = sw.n, sw.h
    b, f = cfg.body, cfg.fluid
    m_line = b.density * np.pi * b.semi_height * b.head_half_width
    ma_line = ca * f.density * np.pi * b.semi_height**2
    assert sw.added_mass == pytest.approx(np.full(n, ma_line), rel=1e-15)
    for angle in (0.0, 0.7):  # body along x, and turned
        phi = np.full(n, angle)
        s, c = np.sin(phi), np.cos(phi)
        m11, m12, m22, Jt = K.added_mass_blocks(sw.mass, sw.inertia, s, c, h, sw.added_mass)
        for force, expected in (((-s, c), m_line + ma_line), ((c, s), m_line)):  # normal, tangent
            fx, fy = 1e-3 * h * force[0], 1e-3 * h * force[1]  # 1 mN/m
            dy = np.zeros(2 * n + 4)
            chain.chain_accelerations(
                n, h, sw.mass, m11, m12, m22, Jt, s, c, np.zeros(n), fx, fy, np.zeros(n), dy
            )
            a1 = dy[n + 2 : n + 4] @ np.array([force[0][0], force[1][0]])
            assert a1 == pytest.approx(1e-3 / expected, rel=1e-12)
            assert np.max(abs(dy[n + 4 :])) < 1e-12 * a1 / L


def test_momentum_changes_only_by_the_tail_flux():
    """Reactive only: body + water slice momentum (R 2) changes by the time integral of the tail
    force (R 7, R 8) alone: to solver tolerance over a whole swimming run."""
    cfg = load_config(
        "prescribed",
        {
            "fluid.model": "reactive",
            "simulation.t_end": 3.0,
            "simulation.rtol": 1e-10,
            "simulation.atol": 1e-13,
            "simulation.output_interval": 0.002,
        },
    )
    b = budgets(simulate(cfg).dataset, cfg)
    t = b["time"]
    p = b["body_momentum"] + b["water_momentum"]
    assert np.abs(b["resistive_force"]).max() == 0.0
    shed = np.array([CubicSpline(t, b["tail_force"][k]).antiderivative()(t) for k in range(2)])
    change = p - p[:, :1]
    assert np.abs(change).max() > 1e-3  # it swims: momentum really moves
    assert np.abs(change - shed).max() < 1e-9 * np.abs(change).max()


def _last_cycles_mean(b, t0):
    t = b["time"]
    sel = t >= t0 - 1e-9
    span = t[sel][-1] - t[sel][0]
    return lambda x: float(np.trapezoid(x[sel], t[sel]) / span), sel


def test_energy_torque_power_equals_wake_shedding_plus_dissipation():
    """Steady muscle-driven swimming under `combined`: mean internal-torque power = mean kinetic
    energy shed at the tail, m_a w^2 (-u) / 2 (Lighthill), + mean resistive dissipation; over the
    last two cycles to 0.5 % (0.22 % here: the residual is the change of kinetic energy, the run
    being steady to 0.2 % per cycle), and instantaneously, integrated, to solver tolerance (R 9)."""
    cfg = load_config(
        "control_combined",
        {
            "simulation.output_interval": 0.002,
            "simulation.rtol": 1e-9,
            "simulation.atol": 1e-12,
            "simulation.steady_tolerance": 0.002,
        },
    )
    res = simulate(cfg)
    assert res.dataset.attrs["steady_reached"] == 1
    b = budgets(res.dataset, cfg)
    t = b["time"]
    total = b["internal_power"] + b["resistive_power"] + b["tail_power"]
    ke = b["body_kinetic_energy"] + b["water_energy"]
    integral = CubicSpline(t, total).antiderivative()(t)
    scale = CubicSpline(t, b["internal_power"]).antiderivative()(t)[-1]
    assert np.abs(ke - ke[0] - integral).max() < 1e-6 * scale
    mean, _ = _last_cycles_mean(b, t[-1] - 2.0)
    p_int = mean(b["internal_power"])
    wake = -mean(b["tail_power"])
    dissipation = -mean(b["resistive_power"])
    assert wake > 0.2 * p_int and dissipation > 0.2 * p_int  # both channels matter
    assert p_int == pytest.approx(wake + dissipation, rel=0.005)
    sel = t >= t[-1] - 2.0 - 1e-9
    d_ke = (ke[-1] - ke[sel][0]) / 2.0
    assert p_int - wake - dissipation == pytest.approx(d_ke, rel=1e-3)


def _zero_thrust(amplitude, speed):
    """Mean thrust (N) in the third cycle and Lighthill's U_L = rms(dh/dt) / rms(dh/ds) at the tail
    (BL/s), starting at `speed` (BL/s), for a heavy untapered body (speed nearly constant)."""
    over = {
        "fluid.model": "reactive",
        "drive.amplitude": amplitude,
        "drive.wavelength": 0.5,
        "simulation.t_end": 3.0,
        "body.young_modulus": 1e6,
        "body.density": 1e4,
        "drive.ramp_time": 1.0,
        "body.taper": 0.0,
    }
    cfg = load_config("prescribed", over)
    sw = Swimmer.from_config(cfg)
    y0 = sw.initial_state()
    y0[sw.n + 2] = -speed * L
    ds = simulate(cfg, initial_state=y0).dataset
    b = budgets(ds, cfg)
    mean, sel = _last_cycles_mean(b, 2.0)
    phi, om = ds.phi.values[:, -1], ds.omega.values[:, -1]
    lateral = ds.vy.values[:, -1] + 0.5 * sw.h * om * np.cos(phi)  # tail point
    u_l = np.sqrt(mean(lateral**2) / mean(np.tan(phi) ** 2)) / L
    com = ds.com_x.values[sel]
    return -mean(b["tail_force"][0]), u_l, (com[0] - com[-1]) / L


def test_lighthill_thrust_balance_small_amplitude():
    """Reactive only, prescribed wave (c = 0.5 BL/s): the speed of zero mean thrust U* tends to
    Lighthill's small-amplitude balance U_L = rms(h_t)/rms(h_s) at the tail as the amplitude -> 0,
    with an error ~ A^2; U_L = c for a pure travelling wave (slip 1), the body's recoil moves the
    tail off it by ~7 % (docs/fluid.md)."""
    c = 0.5
    rows = []
    for k in (8.0, 16.0, 32.0):
        t1, ul1, v1 = _zero_thrust(k, 0.9 * c)
        t2, ul2, v2 = _zero_thrust(k, 1.1 * c)
        assert t1 > 0 > t2  # thrust below, drag above
        u_star = v1 + (v2 - v1) * t1 / (t1 - t2)
        rows.append((u_star / c, u_star / (0.5 * (ul1 + ul2))))
    dev = [abs(r[1] - 1) for r in rows]
    assert dev[0] < dev[1] < dev[2]
    assert dev[0] < 0.01
    assert 3.0 < dev[2] / dev[1] < 5.5 and 3.0 < dev[1] / dev[0] < 5.5  # ~ A^2
    assert all(abs(r[0] - 1) < 0.1 for r in rows)


@pytest.mark.slow
def test_combined_speed_converges_with_n():
    speeds = []
    for n in (21, 42, 84):
        cfg = load_config(
            "prescribed",
            {"fluid.model": "combined", "simulation.n_links": n, "simulation.t_end": 3.0},
        )
        speeds.append(simulate(cfg).metrics()["swim_speed"])
    d1, d2 = abs(speeds[1] - speeds[0]), abs(speeds[2] - speeds[1])
    assert d2 < 0.6 * d1
    assert d2 < 0.01 * speeds[2]


@pytest.mark.slow
def test_combined_run_agrees_with_reference():
    over = {
        "simulation.t_end": 2.0,
        "simulation.stop": "t_end",
        "simulation.rtol": 1e-11,
        "simulation.atol": 1e-14,
    }
    cfg = load_config("reactive_prescribed", over)
    fast = simulate(cfg).metrics()
    ref = simulate(cfg, reference=True).metrics()
    for k, v in ref.items():
        if isinstance(v, float) and k != "wall_time_s" and abs(v) > 1e-12:
            assert fast[k] == pytest.approx(v, rel=1e-6), k


def test_cli_run_combined_prints_metrics(tmp_path):
    import json

    from typer.testing import CliRunner

    from anguilliform.cli import app

    r = CliRunner().invoke(
        app,
        [
            "run",
            "control",
            "--set",
            "fluid.model=combined",
            "--t-end",
            "2",
            "-o",
            str(tmp_path / "c.nc"),
            "--json",
            "--no-plot",
        ],
    )
    assert r.exit_code == 0, r.output
    m = json.loads(r.stdout.strip().splitlines()[-1])
    assert m["swim_speed"] > 0 and 0 < m["wave_speed_ratio"] < 2


def test_fluid_config_rejects_unknown_model():
    from anguilliform.config import ConfigError

    with pytest.raises(ConfigError, match=r"fluid\.model"):
        load_config("control", {"fluid.model": "potential"})
    with pytest.raises(ConfigError, match=r"fluid\.added_mass_coefficient"):
        load_config("control", {"fluid.added_mass_coefficient": -1})


def test_study_table_and_answer_from_metrics():
    from anguilliform.experiments.fluid_study import KEYS, answer, report_section

    def row(ratio, l24, l76):
        return dict.fromkeys(KEYS, 0.5) | {
            "wave_speed_ratio": ratio,
            "phase_lag_24": l24,
            "phase_lag_76": l76,
        }

    table = {"control": {"resistive": row(0.78, 0.0, 0.18), "combined": row(0.83, 0.02, 0.13)}}
    text = report_section(table)
    assert "| control | resistive | 0.780 |" in text and "**combined** | 0.830" in text
    a = answer(table)
    assert "still travels slower" in a and "does not move towards the lamprey's as a whole" in a
    table["control"]["combined"] = row(1.05, 0.08, 0.21)
    assert "no longer travels slower" in answer(table) and "moves towards" in answer(table)
