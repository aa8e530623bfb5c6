"""Midlines out and in (docs/kinematics.md): the model's midline exported and analysed again
gives the model's own wave speed and amplitudes; degraded as a tracker would degrade it (noise,
dropped frames, pixels, a rotated and shifted image), within the error bars measured by
benchmarks/kinematics_noise.py."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from anguilliform import load_config, simulate
from anguilliform.analysis.kinematics import analyse_midline
from anguilliform.analysis.midline import midline_table, model_midline, read_midline, write_midline
from anguilliform.cli import app

_spec = importlib.util.spec_from_file_location(
    "kinematics_noise", Path(__file__).parents[1] / "benchmarks" / "kinematics_noise.py"
)
assert _spec is not None and _spec.loader is not None
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


@pytest.fixture(scope="module")
def run():
    """The prescribed preset, N = 21, 6 s, output every 0.02 s (the benchmark's run)."""
    res = simulate(load_config("prescribed", bench.RUN))
    return res, res.metrics()


def test_midline_points_are_the_chain(run):
    res, _ = run
    mid = model_midline(res.dataset, res.config)
    h = res.config.body.length / 21
    assert mid.sizes["point"] == 22
    seg = np.hypot(np.diff(mid["x"].values, axis=1), np.diff(mid["y"].values, axis=1))
    np.testing.assert_allclose(seg, h, rtol=1e-12)  # inextensible links, ends included
    np.testing.assert_allclose(mid["arclength"].values[-1], res.config.body.length)


@pytest.mark.parametrize("suffix", [".csv", ".nc"])
def test_export_round_trip_is_exact(run, tmp_path, suffix):
    res, _ = run
    mid = model_midline(res.dataset, res.config)
    back = read_midline(write_midline(mid, tmp_path / f"m{suffix}"))
    want = midline_table(mid)
    for k in ("time", "x", "y", "arclength"):
        np.testing.assert_array_equal(getattr(back, k), getattr(want, k))


def test_noiseless_midline_gives_the_model_metrics(run):
    res, m = run
    table = midline_table(model_midline(res.dataset, res.config))
    a = analyse_midline(table, frequency=1.0, noise=0.0)  # interpolating spline: exact data
    # same curvature (the spline of the link angles), same passage times, same regression
    for k in ("curvature_wave_speed", "curvature_wave_speed_convex", "curvature_wave_r2"):
        assert a[k] == pytest.approx(m[k], rel=1e-9)
    # amplitudes: the same end points sampled in time through a cubic spline (0.5 %)
    for k in ("tail_amplitude", "head_amplitude"):
        assert a[k] == pytest.approx(m[k], rel=5e-3)
    # speed of the arclength centroid, not the centre of mass: 0.2 %
    assert a["swim_speed"] == pytest.approx(m["swim_speed"], rel=2e-3)
    assert a["slip"] == pytest.approx(m["slip"], rel=2e-3)
    # the frequency estimated (GCV smoothing, nothing told): within 1 % (the benchmark: +0.9 %)
    b = analyse_midline(table)
    assert b["frequency"] == pytest.approx(1.0, rel=1e-2)
    assert b["curvature_wave_speed"] == pytest.approx(m["curvature_wave_speed"], rel=1.5e-2)


def test_tracked_midline_recovers_the_wave(run):
    """0.2 % BL noise, 5 % frames dropped, pixels, rotated and shifted; GCV, frequency estimated.
    Error bars from benchmarks/kinematics_noise.py (docs/kinematics.md): wave speed ±3 % (sd),
    tail amplitude +0.5 ± 0.5 % (max 1.8 % in 10 seeds); asserted at 8 % and 2 %."""
    res, m = run
    table = midline_table(model_midline(res.dataset, res.config))
    tracked = bench.degrade(table, res.config.body.length, sigma=0.002, drop=0.05, seed=1)
    a = analyse_midline(tracked)
    assert a["body_length"] == pytest.approx(3217.0 * res.config.body.length, rel=5e-3)
    assert a["curvature_wave_speed"] == pytest.approx(m["curvature_wave_speed"], rel=0.08)
    assert a["tail_amplitude"] == pytest.approx(m["tail_amplitude"], rel=0.02)
    assert a["swim_speed"] == pytest.approx(m["swim_speed"], rel=0.01)
    assert a["curvature_wave_r2"] > 0.9
    assert a["max_frame_gap"] >= 0.04 - 1e-9  # a drop was bridged


def test_cli_export_and_analyse(run, tmp_path):
    res, m = run
    nc = res.to_netcdf(tmp_path / "run.nc")
    csv = tmp_path / "mid.csv"
    r = CliRunner().invoke(app, ["kinematics", "export", str(nc), "-o", str(csv)])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(
        app, ["kinematics", "analyse", str(csv), "--frequency", "1", "--noise", "0", "--json"]
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["curvature_wave_speed"] == pytest.approx(m["curvature_wave_speed"], rel=1e-9)
    assert doc["units"]["curvature_wave_speed"] == "BL/s"
    png = tmp_path / "cmp.png"
    r = CliRunner().invoke(app, ["kinematics", "compare", str(csv), str(nc), "-o", str(png)])
    assert r.exit_code == 0, r.output
    assert png.stat().st_size > 0
