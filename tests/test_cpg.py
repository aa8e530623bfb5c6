"""Central pattern generator with edge-cell feedback (docs/cpg.md)."""

import numpy as np
import pytest

from anguilliform import Swimmer, load_config, simulate
from anguilliform.experiments.reproduce_extension import cpg_frequency

SHORT = {"simulation.stop": "t_end"}


@pytest.mark.slow  # 35 s; the locked control case runs by default (test_cpg_without_feedback_reproduces_control)
def test_random_phases_lock_to_uniform_lag_equal_to_bias():
    cfg = load_config(
        "cpg",
        {
            **SHORT,
            "simulation.t_end": 8.0,
            "cpg.initial_phase": "random",
            "cpg.seed": 4,
            "cpg.coupling_descending": 40.0,
            "cpg.coupling_ascending": 40.0,
        },
    )
    ds = simulate(cfg).dataset
    sw = Swimmer.from_config(cfg)
    th = ds.cpg_phase.values[:, sw.active]
    lag0 = np.diff(th[0])
    assert np.ptp(np.mod(lag0, 2 * np.pi)) > 1.0  # really started unlocked
    lag = -np.diff(th[-1])  # theta_k - theta_{k+1}
    wrapped = np.angle(np.exp(1j * (lag - sw.phase_bias)))
    assert np.max(abs(wrapped)) < 1e-3
    assert sw.phase_bias == pytest.approx(2 * np.pi / cfg.simulation.n_links)  # 2 pi h / lambda_a


def test_cpg_without_feedback_reproduces_control():
    over = {**SHORT, "simulation.t_end": 4.0, "simulation.rtol": 1e-9, "simulation.atol": 1e-12}
    a = simulate(load_config("control", over)).metrics()
    b = simulate(load_config("cpg", over)).metrics()
    assert b["cpg_frequency"] == pytest.approx(1.0, rel=1e-9)
    for k in (
        "wave_speed_ratio",
        "swim_speed",
        "slip",
        "tail_amplitude",
        "work_net",
        "phase_lag_76",
    ):
        # the CPG's switches are found by step-size control rather than scheduled: solver tolerance
        assert b[k] == pytest.approx(a[k], rel=1e-5), k


def _entrain(gain, freq):
    cfg = load_config(
        "cpg",
        {
            **SHORT,
            "simulation.t_end": 16.0,
            "muscle.force_density": 0.0,
            "cpg.forcing_amplitude": 20.0,
            "cpg.forcing_region": 0.0,
            "cpg.feedback_gain": gain,
            "cpg.forcing_frequency": freq,
        },
    )
    return cpg_frequency(simulate(cfg))


@pytest.mark.slow  # 7 s: eight forced runs
def test_entrainment_inside_and_outside_the_locking_range():
    assert _entrain(60.0, 1.2) == pytest.approx(1.2, rel=0.01)  # locked
    assert _entrain(0.0, 1.2) == pytest.approx(1.0, rel=1e-6)  # no feedback: own frequency
    f = _entrain(20.0, 1.5)  # weak feedback, far forcing: not locked
    assert abs(f - 1.5) > 0.05 and abs(f - 1.0) < 0.2


def test_feedback_sign_and_tail_phase_lag():
    """With g > 0 (the documented sign: input g x left-side strain through the phase-response curve
    -sin(theta)), stretch of the left side, which peaks in the first half of the left cycle
    (sin(theta) > 0), slows the oscillator. The strain grows towards the tail, so the tail
    oscillators are held back most: the activation wave slows down towards the curvature wave and
    the lag from onset to maximal convex curvature at the tail shrinks. g < 0 does the opposite."""
    over = {**SHORT, "simulation.t_end": 10.0}
    m0 = simulate(load_config("cpg", over)).metrics()
    mp = simulate(load_config("cpg", {**over, "cpg.feedback_gain": 20.0})).metrics()
    mn = simulate(load_config("cpg", {**over, "cpg.feedback_gain": -20.0})).metrics()
    assert mp["phase_lag_76"] < m0["phase_lag_76"] < mn["phase_lag_76"]
    assert mp["activation_wave_speed"] < m0["activation_wave_speed"] < mn["activation_wave_speed"]


def test_perturbation_recovers_and_continuation_is_seamless():
    from anguilliform.experiments.perturbation import perturbation

    r = perturbation(0.0, t_push=4.0, t_end=10.0, yaw_kick=3.0)
    ratio = r["tail_amplitude"] / r["tail_amplitude_unpushed"]
    assert abs(ratio[0] - 1) > 0.02  # the push really disturbs the gait
    assert r["recovered"] and abs(ratio[-1] - 1) < 0.02
    # the unpushed continuation (a restart from the stored state at t_push) reproduces the
    # cycles of an uninterrupted run
    from anguilliform.experiments.perturbation import cycle_series

    whole = cycle_series(simulate(load_config("cpg", {**SHORT, "simulation.t_end": 10.0})))
    after = whole["cycle_end"] > 4.0 + 1e-9
    np.testing.assert_allclose(r["cycle_end"], whole["cycle_end"][after])
    np.testing.assert_allclose(
        r["tail_amplitude_unpushed"], whole["tail_amplitude"][after], rtol=1e-8
    )


def test_report_perturbations_are_computed_once_and_reused(tmp_path, monkeypatch):
    from anguilliform.experiments import perturbation as P

    path = tmp_path / "runs" / "perturbation.json"
    opts = {"t_push": 2.0, "t_end": 4.0}
    first = P.cached_perturbations(path, (0.0,), **opts)
    assert path.exists() and first[0]["gain"] == 0.0

    def must_not_run(*args, **kwargs):
        raise AssertionError("a cached perturbation was recomputed")

    monkeypatch.setattr(P, "perturbation", must_not_run)
    again = P.cached_perturbations(path, (0.0,), **opts)
    np.testing.assert_array_equal(again[0]["tail_amplitude"], first[0]["tail_amplitude"])
    assert again[0]["recovered"] == first[0]["recovered"]
    with pytest.raises(AssertionError, match="recomputed"):  # other options: not the cached run
        P.cached_perturbations(path, (0.0,), t_push=2.0, t_end=5.0)
