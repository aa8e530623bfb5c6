"""The readings search: design, overrides, overlays, --reading."""

import json

import pytest

from anguilliform import load_config
from anguilliform.config import ConfigError
from anguilliform.experiments.readings import (
    DISCRETE,
    apply_reading,
    list_readings,
    load_reading,
    reading_overrides,
    reading_points,
    run_reading,
)


def test_design_has_every_reading_alone_pairs_and_lhs():
    pts = reading_points()
    n = len(DISCRETE)
    assert len(pts) == n + n * (n - 1) // 2 + 150 >= 200
    assert len({json.dumps(p, sort_keys=True) for p in pts}) == len(pts)
    assert [p["reading.id"] for p in pts] == list(range(len(pts)))
    # every point is a valid configuration of every experiment
    for p in pts[:: len(pts) // 12]:
        load_config("no_damping", reading_overrides(p))
    assert len(reading_points(quick=True)) == n + 4


def test_overrides_of_categorical_and_continuous_axes():
    over = reading_overrides(
        {
            "reading.damping_target": 1.0,
            "reading.strain_scale": 0.6,
            "reading.damping_factor": 2.0,
            "reading.id": 3.0,
        }
    )
    assert over == {
        "body.damping_target": "absolute",
        "muscle.strain_scale": 0.6,
        "body.damping": 100.0,
    }
    with pytest.raises(ConfigError, match="unknown reading axis"):
        reading_overrides({"reading.nonsense": 1.0})


def test_failed_reading_is_recorded_not_raised():
    row = run_reading("control", {"reading.nonsense": 1.0})
    assert row["status"] == "failed" and "unknown reading axis" in row["error"]


def test_overlay_damping_factor_is_relative_to_each_preset(tmp_path):
    p = tmp_path / "r.toml"
    p.write_text(
        'description = "x"\n[body]\ndamping_factor = 2.0\n[muscle]\ncurvature_gain = 20.0\n'
    )
    over = load_reading(p)
    assert apply_reading("control", over)["body.damping"] == 100.0
    assert apply_reading("no_damping", over)["body.damping"] == 0.0  # no_damping stays undamped
    assert apply_reading("control", over)["muscle.curvature_gain"] == 20.0


def test_shipped_readings_are_labelled_and_run_with_every_experiment():
    names = list_readings()
    assert "best_fit" in names
    for name, desc in names.items():
        assert desc.startswith("Fitted to the published ratios"), name
        over = load_reading(name)
        for preset in ("control", "no_damping", "stiff", "freq_2hz", "turn"):
            load_config(preset, apply_reading(preset, over))


def test_cli_run_with_a_reading(tmp_path):
    from typer.testing import CliRunner

    from anguilliform.cli import app

    r = CliRunner().invoke(
        app,
        [
            "run",
            "no_damping",
            "--reading",
            "best_fit",
            "--t-end",
            "1.5",
            "--set",
            "simulation.stop=t_end",
            "--json",
            "--no-plot",
            "-o",
            str(tmp_path / "x.nc"),
        ],
    )
    assert r.exit_code == 0, r.output
    assert "fitted to the published ratios" in r.stderr
    m = json.loads(r.stdout)
    assert m["wave_speed_ratio"] is not None
    r = CliRunner().invoke(app, ["run", "control", "--reading", "nonsense"])
    assert r.exit_code == 2 and "no reading named" in r.stderr


@pytest.mark.slow  # 10 s; a sweep with a reading runs by default
def test_search_runs_on_the_sweep_engine_and_resumes(tmp_path):
    from anguilliform.experiments.readings import readings_search

    out = tmp_path / "s"
    c = readings_search(out, quick=True, jobs=1, limit=1, progress=False)  # the defaults only
    assert c == {"total": 1, "done": 1, "ok": 1, "failed": 0, "computed": 1, "unsteady": 0}
    row = json.loads((out / "journal.jsonl").read_text().splitlines()[0])
    assert row["metrics"]["curvature_gain"] == pytest.approx(16.5046)  # already calibrated
    assert row["metrics"]["claims_reproduced"] == sum(
        row["metrics"][f"claim.P{i}"] for i in range(1, 14)
    )
    assert "defaults (spec)" in (out / "readings.md").read_text()
    assert (out / "readings.csv").read_text().count("\n") == 2
    again = readings_search(out, quick=True, jobs=1, limit=1, progress=False)
    assert again["computed"] == 0


def test_sweep_with_a_reading(tmp_path):
    from typer.testing import CliRunner

    from anguilliform.cli import app
    from anguilliform.experiments.readings import load_reading

    spec = tmp_path / "one.toml"
    spec.write_text(
        'base = "control"\ndesign = "points"\n[fixed]\n"simulation.t_end" = 1.5\n'
        '"simulation.stop" = "t_end"\n[[points]]\n"body.taper" = 0.5\n'
    )
    out = tmp_path / "sw"
    r = CliRunner().invoke(
        app, ["sweep", str(spec), "-o", str(out), "--jobs", "1", "--reading", "best_fit"]
    )
    assert r.exit_code == 0, r.output
    fixed = json.loads((out / "spec.json").read_text())["fixed"]
    for k, v in load_reading("best_fit").items():
        if not k.endswith("damping_factor"):
            assert fixed[k] == v, k
    assert fixed["simulation.t_end"] == 1.5
