"""reproduce and animate."""

import json
import re

import imageio.v3 as iio
import pytest

from anguilliform import load_config, open_result, simulate
from anguilliform.experiments.reproduce import reproduce
from anguilliform.viz.plotting import animate


def test_quick_reproduce_writes_report_and_reuses_runs(tmp_path):
    out = tmp_path / "rep"
    first = reproduce(out, jobs=1, quick=True, only=["control", "no_damping"], progress=False)
    assert first["status"] == {"control": "computed", "no_damping": "computed"}
    for f in ("report.md", "report.html", "metrics.json", "runs/control.nc", "runs/no_damping.nc"):
        assert (out / f).exists(), f
    report = (out / "report.md").read_text()
    assert "QUICK SMOKE MODE" in report and "published control" in report
    assert "mode: **quick**" in "".join(report.splitlines()[:4])
    for name in ("metrics.json", "paper.json"):  # a script reading them sees the smoke mode first
        doc = json.loads((out / name).read_text())
        assert next(iter(doc)) == "mode" and doc["mode"] == "quick", name
        assert doc["config_hash"] and "lock_hash" in doc, name
    paper = json.loads((out / "paper.json").read_text())
    assert paper["claims"][0]["id"] == "P1" and paper["claims"][0]["verdict"] in (
        "calibrated",
        "calibration missed",
    )
    assert paper["predictions"] == 12
    assert re.fullmatch(
        r"\d+ of 12 predictions reproduced by the source's analysis; \d+ more within the "
        r"analysis uncertainty; \d+ not reproduced(; \d+ not run)?",
        paper["headline"],
    )
    assert paper["headline"] in report  # the report's summary gives the same counts
    assert not paper["resolution"]["computed"] and "--quick" in paper["resolution"]["reason"]
    assert re.search(r"wall time \d+ s\.", report)  # filled in once the report is complete
    mtimes = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    second = reproduce(out, jobs=1, quick=True, only=["control", "no_damping"], progress=False)
    assert second["status"] == {"control": "reused", "no_damping": "reused"}
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()} == mtimes
    # metrics.json equals the metrics recomputed from the saved run files
    saved = json.loads((out / "metrics.json").read_text())
    for name in ("control", "no_damping"):
        again = open_result(out / "runs" / f"{name}.nc").metrics()
        for k, v in again.items():
            if isinstance(v, float):
                assert saved[name][k] == pytest.approx(v, rel=1e-12), (name, k)


@pytest.mark.slow  # 9 s; run reuse is checked by default by the quick reproduction
def test_changed_configuration_is_recomputed(tmp_path):
    out = tmp_path / "rep"
    reproduce(out, jobs=1, quick=True, only=["control"], progress=False)
    p = out / "runs" / "control.nc"
    # a stale file (made by another configuration) must not be reused
    simulate(
        load_config("control", {"simulation.t_end": 1.0, "simulation.stop": "t_end"}), output=p
    )
    again = reproduce(out, jobs=1, quick=True, only=["control"], progress=False)
    assert again["status"] == {"control": "computed"}


def test_unknown_run_name_rejected(tmp_path):
    with pytest.raises(ValueError, match="--only nonsense"):
        reproduce(tmp_path, quick=True, only=["nonsense"], progress=False)


def test_animation_frame_count(tmp_path):
    res = simulate(
        load_config(
            "control",
            {
                "simulation.t_end": 1.0,
                "simulation.stop": "t_end",
                "simulation.output_interval": 0.01,
            },
        )
    )
    n_samples = res.dataset.sizes["time"]
    path = tmp_path / "swim.gif"
    n = animate(res, path, every=10)
    assert n == len(range(0, n_samples, 10))
    frames = iio.imread(path, index=None)
    assert frames.shape[0] == n


def test_reproduce_cli_quick_only(tmp_path):
    from typer.testing import CliRunner

    from anguilliform.cli import app

    out = tmp_path / "r"
    r = CliRunner().invoke(
        app, ["reproduce", "--quick", "--only", "control", "-o", str(out), "--jobs", "1"]
    )
    assert r.exit_code == 0, r.output
    assert "1 computed" in r.stdout
    assert json.loads((out / "metrics.json").read_text())["control"]["n_links"] == 21
    r = CliRunner().invoke(app, ["reproduce", "--quick", "--only", "nonsense", "-o", str(out)])
    assert r.exit_code == 2 and "--only nonsense" in r.stderr
