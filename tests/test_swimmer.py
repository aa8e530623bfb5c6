"""The integrated muscle-driven swimmer and the wave analysis (spec §4-§7, §9)."""

import numpy as np
import pytest
import xarray as xr

from anguilliform import load_config, simulate
from anguilliform.analysis.passage import measured_onsets
from anguilliform.analysis.waves import wave_analysis

SHORT = {"simulation.t_end": 4.0, "simulation.stop": "t_end"}


@pytest.fixture(scope="module")
def control_short():
    return simulate(load_config("control", SHORT))


def test_control_layout_and_variables(control_short):
    ds = control_short.dataset
    assert ds.sizes["joint"] == 20 and ds.sizes["side"] == 2
    # joints 3..20 carry muscles (s_j >= l/10 with N = 21): 18 joints, 108 muscle states
    assert list(np.flatnonzero(ds.has_muscle.values) + 1) == list(range(3, 21))
    for v in ("stress", "activation", "muscle_length", "muscle_velocity", "calcium_bound"):
        assert ds[v].dims == ("time", "side", "joint")
    assert "phase_lag" in ds and "work_per_joint" in ds
    assert float(ds.stress.max()) > 1e4  # Pa: muscles really produce stress


def test_activation_wave_speed_equals_f_lambda(control_short):
    ds, cfg = control_short.dataset, control_short.config
    m = control_short.metrics()
    assert m["activation_wave_speed"] == pytest.approx(1.0, rel=1e-9)
    # measured from the sampled activation field: equal within one output interval per onset
    w = wave_analysis(ds, cfg)
    t = ds.time.values
    on = measured_onsets(
        t, ds.activation.values[:, 0, w["region"]], m["cycle_start_s"], m["cycle_end_s"]
    )
    dt = cfg.simulation.output_interval
    assert np.max(abs(on - w["t_onset"])) <= dt
    speed = np.polyfit(on, w["s"], 1)[0] / cfg.body.length
    span = (w["s"][-1] - w["s"][0]) / cfg.body.length
    assert speed == pytest.approx(1.0, abs=2 * dt / span)


def test_wave_analysis_recovers_synthetic_speed():
    cfg = load_config("prescribed", {"simulation.t_end": 2.0})
    ds0 = simulate(cfg).dataset
    t = ds0.time.values
    s = ds0.s_joint.values
    # a wave periodic in the analysis cycle (f = 1 Hz): speed c = f lambda
    c = 0.37 * cfg.body.length  # m/s
    lam = c / cfg.frequency  # m
    kappa = np.sin(2 * np.pi * (s[None, :] / lam - cfg.frequency * t[:, None]))
    ds = ds0.assign(curvature=(("time", "joint"), kappa))
    w = wave_analysis(ds, cfg)
    assert w["curvature_wave_speed_convex"] == pytest.approx(0.37, rel=1e-3)
    assert w["curvature_wave_speed_concave"] == pytest.approx(0.37, rel=1e-3)
    assert w["curvature_wave_speed_harmonic"] == pytest.approx(
        0.37, rel=1e-9
    )  # exact for a sinusoid


def test_no_stimulus_stays_straight_and_still():
    cfg = load_config(
        "control", {**SHORT, "simulation.t_end": 2.0, "activation.head_fraction": 0.99}
    )
    ds = simulate(cfg).dataset
    assert int(ds.has_muscle.sum()) == 0
    assert np.max(abs(ds.stress.values)) == 0.0
    assert np.max(abs(ds.phi.values)) == 0.0
    assert np.max(abs(ds.com_x - ds.com_x[0])) == 0.0


def test_stimulated_muscles_without_force_leave_the_body_straight():
    cfg = load_config(
        "control",
        {
            **SHORT,
            "simulation.t_end": 2.0,
            "muscle.left_force_factor": 0.0,
            "muscle.right_force_factor": 0.0,
        },
    )
    ds = simulate(cfg).dataset
    assert float(ds.calcium_bound.max()) > 0.5 and float(ds.stress.max()) > 1e4  # muscles work
    assert np.max(abs(ds.phi.values)) == 0.0
    assert np.max(abs(ds.com_x - ds.com_x[0])) == 0.0


def test_straight_mean_path_and_left_right_mirror():
    base = {**SHORT, "simulation.t_end": 6.0}
    a = simulate(load_config("control", base))
    assert abs(np.degrees(a.metrics()["heading_drift"])) < 0.5
    # the mirror image: the right side leads and the force factors are swapped -> y -> -y.
    # Exact in the equations; numerically the two runs' step sequences differ at round-off (the
    # states are stored in another order), so they agree to the integration tolerance: run tight.
    tight = {"simulation.rtol": 1e-10, "simulation.atol": 1e-13}
    over = {**base, **tight, "muscle.right_force_factor": 0.7}
    r = simulate(load_config("control", over)).dataset
    m = simulate(
        load_config(
            "control",
            {**base, **tight, "muscle.left_force_factor": 0.7, "activation.leading_side": "right"},
        )
    ).dataset
    assert np.max(abs(r.com_y.values)) > 1e-3
    np.testing.assert_allclose(m.com_x.values, r.com_x.values, atol=1e-9)
    np.testing.assert_allclose(m.com_y.values, -r.com_y.values, atol=1e-9)
    np.testing.assert_allclose(m.phi.values, -r.phi.values, atol=1e-7)


def test_turn_towards_stronger_side_on_a_circle():
    cfg = load_config("turn", {**SHORT, "simulation.t_end": 12.0})  # steady from about 11 s
    res = simulate(cfg)
    m = res.metrics()
    assert m["steady"]
    # Left muscles stronger. Facing d = -t, the right-hand side (d rotated clockwise, z up) is
    # +n, as spec §1 defines it; so a turn to the left is a counter-clockwise heading change.
    # The animal turns towards its stronger side: the heading drift is positive.
    assert m["heading_drift"] > np.radians(2)
    assert m["turning_radius"] > 0
    ds = res.dataset
    t = ds.time.values
    sel = t >= 3.0
    x, y = ds.com_x.values[sel], ds.com_y.values[sel]
    a = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    cx, cy, _ = np.linalg.lstsq(a, x**2 + y**2, rcond=None)[0]
    r = np.hypot(x - cx, y - cy)
    assert np.std(r) < 0.05 * r.mean()
    assert m["turning_radius"] == pytest.approx(r.mean() / cfg.body.length, rel=0.1)


# Control metrics over 4 s at N = 21, recorded from this code at rtol = 1e-10, atol = 1e-13.
CONTROL_4S = {
    "wave_speed_ratio": 0.7503648232429463,
    "swim_speed": 0.28874547764543285,
    "slip": 0.38480678824671594,
    "tail_amplitude": 0.16057409290493577,
    "head_amplitude": 0.035941468945770404,
    "work_net": 0.00036538245458765656,
    "phase_lag_76": 0.19448626063671057,
}


def test_control_regression():
    """At the default rtol = 1e-6 the metrics differ from the tight-tolerance values by < 3e-6
    relative (0.2e-6 ratio, 1.7e-6 speed, 1.5e-6 slip, 2.5e-6 phase lag), so 3e-5 is ten times the solver
    error and any change of the model or the analysis larger than that fails."""
    m = simulate(load_config("control", SHORT)).metrics()
    for k, v in CONTROL_4S.items():
        assert m[k] == pytest.approx(v, rel=3e-5), k


def test_every_experiment_preset_loads_and_extends_control():
    from anguilliform import list_presets

    names = set(list_presets())
    expected = {
        "control",
        "turn",
        "no_fluid",
        "stiff",
        "no_taper",
        "no_damping",
        "no_lv",
        "no_lv_half",
        "no_length",
        "no_velocity",
        "no_length_half",
        "no_velocity_half",
        "freq_2hz",
    }
    assert expected <= names
    control = load_config("control")
    for n in expected - {"control"}:
        c = load_config(n)
        assert c.muscle.curvature_gain == control.muscle.curvature_gain  # one calibration


def test_per_joint_arrays_roundtrip(tmp_path, control_short):
    p = control_short.to_netcdf(tmp_path / "c.nc")
    ds = xr.open_dataset(p, engine="h5netcdf")
    assert ds.work_per_joint.dims == ("side", "joint")
    total = float(ds.work_per_joint.sum())
    assert total == pytest.approx(control_short.metrics()["work_net"], rel=1e-12)
    ds.close()


# slow: 9-26 s of numpy integration each; the compiled and numpy rhs are compared at random states
# of the prescribed and muscle drives, both fluids and both dampings by default
# (tests/test_numerics.py; the CPG has no numpy reference)
@pytest.mark.slow
@pytest.mark.parametrize("preset", ["control", "prescribed"])
def test_fast_path_agrees_with_numpy_reference(preset):
    """Compiled O(N) kernel + compiled DOPRI5 vs plain numpy dense-Lagrange rhs with DOP853."""
    over = {
        "simulation.t_end": 2.0,
        "simulation.stop": "t_end",
        "simulation.rtol": 1e-11,
        "simulation.atol": 1e-14,
    }
    # at rtol 1e-9 the heading drift of the two paths still differs by 1e-6 relative (solver
    # error, not model error: both move together as rtol shrinks), hence 1e-11
    cfg = load_config(preset, over)
    fast = simulate(cfg).metrics()
    ref = simulate(cfg, reference=True).metrics()
    for k, v in ref.items():
        if isinstance(v, float) and k not in ("wall_time_s",) and abs(v) > 1e-12:
            assert fast[k] == pytest.approx(v, rel=1e-6), k
