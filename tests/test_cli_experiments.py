"""``anguilliform calibrate`` and ``anguilliform sweep-report``: what they compute and write.

calibrate runs on a stand-in simulation with a known ratio(c_zeta) (a real calibration is many
control runs); sweep-report on hand-built sweep directories with known metric values."""

import dataclasses
import json
import re

import numpy as np
import pytest
from typer.testing import CliRunner

import anguilliform.experiments.calibrate as cal
from anguilliform import load_config
from anguilliform.cli import app
from anguilliform.experiments.sweep import Journal, SweepSpec

WIDE = {"COLUMNS": "200"}


def _invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args], env=WIDE)


# ---- calibrate ----------------------------------------------------------------------------------


class _Run:
    def __init__(self, gain: float):
        self.gain = gain

    def metrics(self):
        # a monotone stand-in for the control case: ratio = c_zeta / 20
        return {"wave_speed_ratio": self.gain / 20.0, "swim_speed": 0.4, "slip": 0.5}


@pytest.fixture
def fake_runs(monkeypatch):
    gains = []

    def simulate(cfg):
        gains.append(cfg.muscle.curvature_gain)
        return _Run(cfg.muscle.curvature_gain)

    monkeypatch.setattr(cal, "simulate", simulate)
    return gains


def test_calibrate_finds_the_root_and_prints_how_to_use_it(fake_runs):
    r = _invoke(["calibrate", "--target", "0.5", "--lo", "2", "--hi", "40"])
    assert r.exit_code == 0, r.output
    text = " ".join(r.stdout.split())
    (gain,) = re.findall(r"c_zeta = ([\d.]+)", text)
    assert float(gain) == pytest.approx(10.0, abs=1e-3)  # 0.5 * 20
    assert fake_runs[:2] == [2.0, 40.0]  # the bracket's ends first
    shipped = load_config("control").muscle.curvature_gain
    assert f"(shipped default: {shipped:.6g})" in text
    assert "ratio 0.5000" in text
    assert f"{len(fake_runs)} runs" in text  # every run made, each c_zeta once
    assert fake_runs[-1] == pytest.approx(float(gain), rel=1e-5)
    assert f"--set muscle.curvature_gain={float(gain):.6g}" in text


def test_calibrate_target_not_bracketed_is_exit_2(fake_runs):
    r = _invoke(["calibrate", "--target", "0.5", "--lo", "20", "--hi", "40"])  # ratios 1 .. 2
    assert r.exit_code == 2, r.output
    msg = " ".join(r.stderr.split())
    assert "bracket [20.0, 40.0] gives ratios 1.0000, 2.0000" in msg and "not bracketed" in msg
    assert fake_runs == [20.0, 40.0]


@pytest.mark.parametrize("lo,hi", [("10", "5"), ("0", "5"), ("-1", "5"), ("5", "5")])
def test_calibrate_bad_bracket_refused_before_any_run(fake_runs, lo, hi):
    r = _invoke(["calibrate", "--lo", lo, "--hi", hi])
    assert r.exit_code == 2, r.output
    assert f"--lo = {float(lo)}, --hi = {float(hi)}: need 0 < lo < hi" in r.stderr
    assert fake_runs == []


# ---- sweep-report -------------------------------------------------------------------------------


def _write_sweep(directory, spec: SweepSpec, rows):
    """A finished sweep directory: journal, results.nc and spec.json, as `sweep` writes them."""
    directory.mkdir()
    journal = Journal(directory)
    for i, (point, status, metrics) in enumerate(rows):
        journal.add(
            {
                "key": f"k{i}",
                "index": i,
                "point": point,
                "status": status,
                "error": "" if status == "ok" else "boom: step cap",
                "metrics": metrics,
                "wall_time_s": 0.5,
            }
        )
    journal.write_table([f"k{i}" for i in range(len(rows))])
    (directory / "spec.json").write_text(json.dumps(dataclasses.asdict(spec)))


def test_sweep_report_of_a_grid_with_a_failed_run(tmp_path):
    params = {"drive.amplitude": {"values": [8.0, 16.0]}, "body.damping": {"values": [25.0, 50.0]}}
    spec = SweepSpec("g", "prescribed", "grid", params)
    rows = []
    for p in spec.points():
        failed = p == {"drive.amplitude": 16.0, "body.damping": 50.0}
        m = {} if failed else {"swim_speed": p["drive.amplitude"] / p["body.damping"], "slip": 0.5}
        rows.append((p, "failed" if failed else "ok", m))
    d = tmp_path / "sw"
    _write_sweep(d, spec, rows)
    r = _invoke(["sweep-report", d])
    assert r.exit_code == 0, r.output
    assert f"wrote {d / 'report.md'}" in " ".join(r.stdout.split())
    report = (d / "report.md").read_text()
    assert "base `prescribed`, design `grid`" in report
    assert "4 runs: 3 ok, 1 failed; total run time 2 s" in report
    assert "| 3 | boom: step cap |" in report  # the failed run and its error
    # the default metrics the table has, one response figure each (no Sobol' for a grid)
    assert sorted(p.name for p in d.glob("*.png")) == [
        "response_slip.png",
        "response_swim_speed.png",
    ]
    assert "![response_swim_speed.png](response_swim_speed.png)" in report
    assert "Sobol" not in report
    r = _invoke(["sweep-report", d, "--metrics", " slip , "])  # names stripped, blanks dropped
    assert r.exit_code == 0, r.output
    assert "![response_swim_speed.png]" not in (d / "report.md").read_text()


def test_sweep_report_sobol_indices_of_a_known_function(tmp_path):
    # y = x1 exactly: x1 carries all the variance (S1 = ST = 1), x2 none (S1 = ST = 0)
    params = {
        "body.damping": {"low": 10.0, "high": 60.0},
        "drive.amplitude": {"low": 5.0, "high": 20.0},
    }
    spec = SweepSpec("s", "prescribed", "sobol", params, samples=64, seed=3)
    rows = [(p, "ok", {"swim_speed": p["body.damping"]}) for p in spec.points()]
    d = tmp_path / "sob"
    _write_sweep(d, spec, rows)
    r = _invoke(["sweep-report", d, "--metrics", "swim_speed"])
    assert r.exit_code == 0, r.output
    report = (d / "report.md").read_text()
    found = {
        n: (float(s1), float(st))
        for n, s1, st in re.findall(
            r"\| swim_speed \| (\S+) \| (-?[\d.]+) ± [\d.]+ \| (-?[\d.]+) ± [\d.]+ \|", report
        )
    }
    assert set(found) == {"body.damping", "drive.amplitude"}
    np.testing.assert_allclose(found["body.damping"], [1.0, 1.0], atol=0.05)
    np.testing.assert_allclose(found["drive.amplitude"], [0.0, 0.0], atol=0.05)
    assert (d / "sobol_indices.png").exists() and (d / "response_swim_speed.png").exists()


@pytest.mark.parametrize(
    "make,words",
    [
        ("nothing", ["no results.nc (run `anguilliform sweep` first)"]),
        ("bad spec", ["not a readable sweep directory"]),
        ("no metric", ["--metrics : none given", "(available: swim_speed)"]),
    ],
)
def test_sweep_report_refusals_are_one_line_exit_2(tmp_path, make, words):
    spec = SweepSpec("g", "prescribed", "grid", {"body.damping": {"values": [25.0]}})
    d = tmp_path / "sw"
    if make == "nothing":
        d.mkdir()
        args = ["sweep-report", d]
    else:
        _write_sweep(d, spec, [({"body.damping": 25.0}, "ok", {"swim_speed": 0.3})])
        if make == "bad spec":
            (d / "spec.json").write_text("{not json")
        args = ["sweep-report", d, *(["--metrics", ","] if make == "no metric" else [])]
    before = sorted(p.name for p in d.iterdir())
    r = _invoke(args)
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for w in words:
        assert w in lines[0], lines[0]
    assert sorted(p.name for p in d.iterdir()) == before  # no report, no figure
