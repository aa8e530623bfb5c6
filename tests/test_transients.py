"""Transients are never shown as results: steadiness and speed drift of every run, null
wave speeds where the passage times do not fit a travelling wave, the turning radius of steady
turns only, and sweeps that count, mark and exclude their unsteady points."""

import dataclasses
import json
import math
import re

import numpy as np
import pytest
from typer.testing import CliRunner

from anguilliform import load_config, open_result, simulate
from anguilliform.analysis.metrics import METRIC_UNITS
from anguilliform.analysis.passage import fit_r2
from anguilliform.analysis.swimming import MIN_TURN_DRIFT, speed_drift
from anguilliform.analysis.waves import MIN_WAVE_R2
from anguilliform.cli import app
from anguilliform.experiments.sweep import Journal, SweepSpec

WIDE = {"COLUMNS": "200"}


def test_fit_r2_of_a_travelling_wave_and_of_scrambled_times():
    s = np.linspace(0.01, 0.3, 20)
    period = 1.0
    t = 0.2 + s / 0.25  # a wave at 0.25 m/s, passage times beyond one period: unwrapped
    assert fit_r2(s, np.mod(t, period), period) == pytest.approx(1.0, abs=1e-12)
    scrambled = np.random.default_rng(1).permutation(np.mod(t, period) * 0.4)
    assert fit_r2(s, scrambled, period) < MIN_WAVE_R2


def test_transient_run_is_not_steady_warns_and_the_file_gives_the_same_drift(tmp_path):
    path = tmp_path / "c.nc"
    r = CliRunner().invoke(
        app,
        [
            "run",
            "control",
            "--t-end",
            "3",
            "--set",
            "simulation.stop=t_end",
            "-o",
            str(path),
            "--json",
        ],
        env=WIDE,
    )
    assert r.exit_code == 0, r.output
    m = json.loads(r.stdout.strip().splitlines()[-1])
    tol = load_config("control").simulation.steady_tolerance
    assert m["steady"] is False and m["steady_reached"] is False
    assert m["speed_drift_per_cycle"] > tol  # the cycle speed still rises in the third cycle
    warning = " ".join(r.stderr.split())
    assert warning.count("warning: not steady") == 1
    assert f"{100 * m['speed_drift_per_cycle']:.3g} %" in warning and "1 %" in warning
    # recomputed from the file (the dataset alone) equal to the run's
    res = open_result(path)
    again = res.metrics()
    assert again["speed_drift_per_cycle"] == m["speed_drift_per_cycle"]
    assert again["steady"] is False
    # by hand: cycle-mean speeds of the last two cycles from the centre of mass
    ds = res.dataset
    t = ds.time.values
    com = [
        np.array([np.interp(e, t, ds.com_x.values), np.interp(e, t, ds.com_y.values)])
        for e in (3.0, 2.0, 1.0)
    ]
    v3, v2 = np.hypot(*(com[0] - com[1])), np.hypot(*(com[1] - com[2]))
    assert m["speed_drift_per_cycle"] == pytest.approx(abs(v3 - v2) / v3, rel=1e-12)
    assert METRIC_UNITS["steady"] == "boolean" and METRIC_UNITS["speed_drift_per_cycle"] == "1"


def test_fewer_than_three_cycles_is_not_steady_with_a_note():
    cfg = load_config("control", {"simulation.t_end": 1.5, "simulation.stop": "t_end"})
    m = simulate(cfg).metrics()
    assert m["steady"] is False and m["speed_drift_per_cycle"] is None
    assert "three" in m["notes"]["steady"]


def test_steady_run_and_a_steady_turn():
    control = simulate(load_config("control")).metrics()
    tol = load_config("control").simulation.steady_tolerance
    assert control["steady_reached"] and control["steady"]
    assert control["speed_drift_per_cycle"] <= tol
    # a straight swimmer: heading drift far below 1° per cycle, no radius (a straight path is not a turn)
    assert abs(control["heading_drift"]) < 0.1 * MIN_TURN_DRIFT
    assert control["turning_radius"] is None and "not a turn" in control["notes"]["turning_radius"]
    turn = simulate(load_config("turn")).metrics()
    assert turn["steady"] and turn["heading_drift_spread"] <= 0.1
    # R = path per cycle / heading change per cycle: U T / |Δψ| (BL)
    assert turn["turning_radius"] == pytest.approx(
        turn["swim_speed"] / abs(turn["heading_drift"]), rel=0.02
    )
    assert 1.0 < turn["turning_radius"] < 4.0
    assert "turning_radius" not in turn["notes"]


def test_speed_drift_of_a_body_that_does_not_swim_is_measured_against_the_floor():
    cfg = load_config("no_fluid", {"simulation.t_end": 4.0, "simulation.stop": "t_end"})
    res = simulate(cfg)
    drift, n = speed_drift(res.dataset, cfg)
    assert n == 4
    assert res.metrics()["swim_speed"] < 1e-6  # the centre of mass stays put without water
    assert drift is not None and math.isfinite(drift)


def test_no_travelling_wave_gives_null_ratios_with_notes():
    cfg = load_config(
        "cpg_feedback",
        {"cpg.feedback_gain": 1e6, "simulation.t_end": 2.0, "simulation.n_links": 11},
    )
    m = simulate(cfg).metrics()
    assert m["curvature_wave_r2"] < MIN_WAVE_R2 or m["activation_wave_r2"] < MIN_WAVE_R2
    assert m["wave_speed_ratio"] is None and m["slip"] is None
    assert m["wave_speed_ratio_min"] is None and m["wave_speed_ratio_max"] is None
    assert all(v is None for v in m["wave_speed_ratio_variants"].values())
    assert "travelling" in m["notes"]["wave_speed_ratio"]
    assert "wave_speed_ratio_variants" in m["notes"]
    json.dumps(m)  # storable


# ---- sweeps -------------------------------------------------------------------------------------


def _write_sweep(directory, spec: SweepSpec, rows):
    directory.mkdir()
    journal = Journal(directory)
    for i, (point, metrics) in enumerate(rows):
        journal.add(
            {
                "key": f"k{i}",
                "index": i,
                "point": point,
                "status": "ok",
                "error": "",
                "metrics": metrics,
                "wall_time_s": 0.5,
            }
        )
    journal.write_table([f"k{i}" for i in range(len(rows))])
    (directory / "spec.json").write_text(json.dumps(dataclasses.asdict(spec)))


def _indices(report: str, metric: str) -> dict[str, tuple[float, float]]:
    return {
        n: (float(a), float(b))
        for n, a, b in re.findall(
            rf"\| {metric} \| (\S+) \| (-?[\d.]+) ± [\d.]+ \| (-?[\d.]+) ± [\d.]+ \|", report
        )
    }


def test_sweep_report_counts_marks_and_excludes_unsteady_points(tmp_path):
    # y = x1 on steady points; the unsteady ones (x2 > 17, a quarter of the design) carry a
    # transient 100 + 50 x2 that, kept, makes x2 matter
    params = {
        "body.damping": {"low": 10.0, "high": 60.0},
        "drive.amplitude": {"low": 5.0, "high": 20.0},
    }
    spec = SweepSpec("s", "prescribed", "sobol", params, samples=64, seed=3)
    rows = []
    for p in spec.points():
        steady = p["drive.amplitude"] <= 17.0
        y = p["body.damping"] if steady else 100 + 50 * p["drive.amplitude"]
        rows.append(
            (
                p,
                {
                    "swim_speed": y,
                    "steady": steady,
                    "wave_speed_ratio": None,
                    "speed_drift_per_cycle": 0.001 if steady else 0.2,
                },
            )
        )
    n_bad = sum(not r[1]["steady"] for r in rows)
    d = tmp_path / "sob"
    _write_sweep(d, spec, rows)
    run = CliRunner().invoke(
        app, ["sweep-report", str(d), "--metrics", "swim_speed,wave_speed_ratio"], env=WIDE
    )
    assert run.exit_code == 0, run.output
    assert f"{n_bad} of {len(rows)} ok points are not steady" in " ".join(run.stdout.split())
    report = (d / "report.md").read_text()
    assert f"**{n_bad} of {len(rows)} successful runs are not steady**" in report
    assert "| unsteady run | speed drift per cycle |" in report and "| 0.2 |" in report
    assert "swim_speed:" in report and "base samples left out" in report
    found = _indices(report, "swim_speed")
    np.testing.assert_allclose(found["body.damping"], [1.0, 1.0], atol=0.1)
    np.testing.assert_allclose(found["drive.amplitude"], [0.0, 0.0], atol=0.1)
    assert not _indices(report, "wave_speed_ratio")  # null everywhere: NaN, no indices
    run = CliRunner().invoke(
        app, ["sweep-report", str(d), "--metrics", "swim_speed", "--include-transients"], env=WIDE
    )
    assert run.exit_code == 0, run.output
    kept = _indices((d / "report.md").read_text(), "swim_speed")
    assert kept["drive.amplitude"][1] > 0.3  # the transients dominate when kept
