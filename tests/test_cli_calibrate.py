"""``anguilliform calibrate [PRESET] [--set k=v]... [--n-links N]``: c_zeta recalibrated for a
modified body or a finer chain, on a stand-in simulation with a known ratio(c_zeta); with no
arguments the control case at the published ratio 0.78, bracket 5-60."""

import re

import pytest
from typer.testing import CliRunner

import anguilliform.experiments.calibrate as cal
from anguilliform import load_config
from anguilliform.cli import app

WIDE = {"COLUMNS": "300"}


def _invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args], env=WIDE)


class _Run:
    def __init__(self, gain: float):
        self.gain = gain

    def metrics(self):
        return {"wave_speed_ratio": self.gain / 20.0, "swim_speed": 0.4, "slip": 0.5}


@pytest.fixture
def fake_runs(monkeypatch):
    configs = []

    def simulate(cfg):
        configs.append(cfg)
        return _Run(cfg.muscle.curvature_gain)

    monkeypatch.setattr(cal, "simulate", simulate)
    return configs


def test_no_arguments_calibrate_the_control_case_at_the_published_ratio(monkeypatch):
    calls = []

    def fake(*args, **kwargs):
        calls.append((args, kwargs))
        return cal.CalibrationResult(
            16.5, {"wave_speed_ratio": 0.78, "swim_speed": 0.38, "slip": 0.49}, []
        )

    monkeypatch.setattr(cal, "calibrate", fake)
    r = _invoke(["calibrate"])
    assert r.exit_code == 0, r.output
    (args, kwargs) = calls[0]
    assert args == ("control",) and kwargs == {
        "target": 0.78,
        "bracket": (5.0, 60.0),
        "overrides": None,
    }
    text = " ".join(r.stdout.split())
    assert "control: ratio 0.7800" in text
    assert "To use it: anguilliform run control --set muscle.curvature_gain=16.5" in text
    assert "To ship it" in text


def test_preset_set_and_n_links_reach_every_run(fake_runs):
    bracket = ["--target", "0.5", "--lo", "2", "--hi", "40"]
    r = _invoke(["calibrate", "no_taper", "--set", "body.damping=30", "--n-links", "42", *bracket])
    assert r.exit_code == 0, r.output
    text = " ".join(r.stdout.split())
    (gain,) = re.findall(r"c_zeta = ([\d.]+)", text)
    assert float(gain) == pytest.approx(10.0, abs=1e-3)
    assert len(fake_runs) > 2
    for cfg in fake_runs:
        assert cfg.name == "no_taper" and cfg.simulation.n_links == 42
        assert cfg.body.damping == 30.0 and cfg.body.taper == 0.0
    shipped = load_config("no_taper").muscle.curvature_gain
    assert f"(shipped default: {shipped:.6g})" in text
    assert (
        "To use it: anguilliform run no_taper --set body.damping=30 --set simulation.n_links=42 "
        f"--set muscle.curvature_gain={float(gain):.6g}"
    ) in text
    assert "To ship it" not in text  # a recalibration for another body is not the shipped gain


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--set", "muscle.curvature_gain=3"], "that is what calibrate finds"),
        (["--set", "body.taper=2"], "body.taper"),
        (["nosuch"], "no preset or TOML file named 'nosuch'"),
    ],
)
def test_bad_input_refused_before_any_run(fake_runs, args, message):
    r = _invoke(["calibrate", *args])
    assert r.exit_code == 2, r.output
    assert message in " ".join(r.stderr.split())
    assert fake_runs == []


def test_n_links_out_of_range_refused(fake_runs):
    r = _invoke(["calibrate", "--n-links", "1"])
    assert r.exit_code == 2
    assert fake_runs == []


def test_calibrate_runs_each_curvature_gain_once(fake_runs):
    """Brent's method re-evaluates the bracket's ends and may return a point it tried: every
    c_zeta is simulated once, and the reported evaluations are exactly the runs made."""
    result = cal.calibrate(target=0.78, bracket=(5.0, 60.0))
    gains = [cfg.muscle.curvature_gain for cfg in fake_runs]
    assert len(gains) == len(set(gains))
    assert [g for g, _ in result.evaluations] == gains
    assert result.curvature_gain == pytest.approx(0.78 * 20.0, abs=1e-4)
