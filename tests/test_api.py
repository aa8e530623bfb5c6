"""The public API: validated configuration changes, ``Result.plot`` (the command's figures),
``anguilliform.sweep`` (a gridded, CF-labelled dataset of a sweep directory, old or new) and the
sweep report a scientist reads (description, every point, units, log axes)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure

import anguilliform as ag
from anguilliform.experiments.sweep import Journal, sweep_report
from anguilliform.experiments.sweep.report import _log_spaced, axis_label

GRID = {
    "description": "E by damping, for the test",
    "base": "prescribed",
    "fixed": {"simulation.t_end": 1.0, "simulation.n_links": 8},
    "parameters": {
        "body.young_modulus": {"values": [500.0, 1000.0, 2000.0]},
        "body.damping": {"values": [25.0, 50.0]},
    },
}


def _fake_metrics(point: dict) -> dict:
    """Metrics that identify their point (so that the test can find each value's place)."""
    e, g = point["body.young_modulus"], point.get("body.damping", 0.0)
    return {"swim_speed": e / 1e4 + g / 1e3, "wave_speed_ratio": 0.5, "steady": g > 30.0}


def _directory(tmp_path: Path, data: dict, skip: tuple[int, ...] = (), fail: tuple[int, ...] = ()):
    """A sweep directory as the engine writes it (spec.json, journal, results.nc), with made-up
    metrics and no run: points in ``skip`` not run yet, those in ``fail`` failed."""
    spec = ag.sweep.spec(data, "t")
    points, keys = spec.resolve()
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "spec.json").write_text(json.dumps(spec.record(keys), default=str))
    journal = Journal(out)
    for i, (k, p) in enumerate(zip(keys, points, strict=True)):
        if i in skip:
            continue
        failed = i in fail
        journal.add(
            {
                "key": k,
                "index": i,
                "point": p,
                "status": "failed" if failed else "ok",
                "error": "SimulationError: blew up" if failed else "",
                "metrics": {} if failed else _fake_metrics(p),
                "wall_time_s": 1.0,
            }
        )
    journal.write_table(keys, {"anguilliform_version": ag.__version__})
    return spec, out


def test_replace_is_validated():
    cfg = ag.load_config("control")
    assert cfg.replace("body.damping", 25.0).body.damping == 25.0
    assert cfg.body.damping == 50.0  # immutable: a new configuration
    with pytest.raises(ag.ConfigError, match=r"body\.damping.*-1"):
        cfg.replace("body.damping", -1.0)


def test_grid_sweep_is_gridded(tmp_path):
    _, out = _directory(tmp_path, GRID, skip=(5,), fail=(1,))
    ds = ag.sweep.open(out)
    assert ds["swim_speed"].dims == ("body_young_modulus", "body_damping")
    assert ds["body_young_modulus"].values.tolist() == [500.0, 1000.0, 2000.0]
    assert ds["body_damping"].values.tolist() == [25.0, 50.0]
    for e in (500.0, 1000.0):
        for g in (25.0, 50.0):
            cell = ds.sel(body_young_modulus=e, body_damping=g)
            if (e, g) == (500.0, 50.0):  # design point 1: failed
                assert cell["status"].item() == "failed" and "blew up" in cell["error"].item()
                assert np.isnan(cell["swim_speed"].item())
            else:
                assert cell["status"].item() == "ok"
                assert cell["swim_speed"].item() == pytest.approx(e / 1e4 + g / 1e3)
                assert cell["steady"].item() == (g > 30.0)
    last = ds.sel(body_young_modulus=2000.0, body_damping=50.0)  # design point 5: not run
    assert last["status"].item() == "not run" and np.isnan(last["swim_speed"].item())
    assert ds["design_index"].values.tolist() == [[0, 1], [2, 3], [4, 5]]
    assert ds.attrs["sweep_description"] == GRID["description"]


def test_random_design_has_a_flat_point_dimension(tmp_path):
    data = {
        "base": "prescribed",
        "design": "random",
        "samples": 5,
        "fixed": {"simulation.t_end": 1.0},
        "parameters": {"body.young_modulus": {"low": 500.0, "high": 2000.0, "scale": "log"}},
    }
    spec, out = _directory(tmp_path, data)
    ds = ag.sweep.open(out)
    assert ds["swim_speed"].dims == ("point",) and ds.sizes["point"] == 5
    e = ds["body_young_modulus"]
    assert e.dims == ("point",)
    assert e.values.tolist() == [p["body.young_modulus"] for p in spec.points()]
    np.testing.assert_allclose(ds["swim_speed"].values, e.values / 1e4)  # no damping in points


def _assert_cf(ds: xr.Dataset) -> None:
    cf_units = pytest.importorskip("cf_units")
    for key in ("Conventions", "title", "history", "source", "references"):
        assert ds.attrs.get(key), key
    for name in [*ds.data_vars, *ds.coords]:
        assert "." not in str(name), name
        var = ds[name]
        assert var.attrs.get("long_name"), f"{name}: no long_name"
        if var.dtype.kind == "f" and "flag_values" not in var.attrs:
            unit = var.attrs.get("units")
            assert unit and not any(b in unit for b in ("BL", "cycle", "per")), (name, unit)
            cf_units.Unit(unit)  # UDUNITS-valid, or raises


def test_every_variable_has_units_and_long_name(tmp_path):
    _, out = _directory(tmp_path, GRID, fail=(2,))
    ds = ag.sweep.open(out)
    _assert_cf(ds)
    assert ds["swim_speed"].attrs["units"] == "1/s"  # body lengths per second
    assert ds["body_young_modulus"].attrs["units"] == "Pa"
    assert ds["body_damping"].attrs["config_key"] == "body.damping"
    assert np.asarray(ds["steady"].attrs["flag_values"]).tolist() == [0, 1]


def test_results_file_keeps_its_layout_and_old_files_open(tmp_path):
    _, out = _directory(tmp_path, GRID)
    flat = xr.load_dataset(out / "results.nc", engine="h5netcdf")
    assert flat["metric.swim_speed"].dims == ("run",)  # the command line's and older readers'
    assert flat["metric.swim_speed"].attrs["units"] == "1/s"
    assert flat.attrs["Conventions"] == "CF-1.10"
    # a table written before the attributes existed: the same dataset, the same attributes
    bare = flat.copy()
    bare.attrs = {"anguilliform_version": ag.__version__}
    for v in [*bare.data_vars, *bare.coords]:
        bare[v].attrs = {}
    (out / "results.nc").unlink()
    bare.to_netcdf(out / "results.nc", engine="h5netcdf")
    new = ag.sweep.open(out)
    _assert_cf(new)
    assert new["swim_speed"].sel(body_young_modulus=1000.0, body_damping=25.0).item() == (
        pytest.approx(0.125)
    )


def test_sweep_run_end_to_end():
    """Two real points, a temporary directory: the dataset comes back, nothing is left."""
    data = {
        "base": "prescribed",
        "fixed": {"simulation.t_end": 1.0, "simulation.n_links": 8},
        "parameters": {"drive.amplitude": {"values": [8.0, 16.0]}},
    }
    ds = ag.sweep.run(data, jobs=1)
    assert ds["status"].values.tolist() == ["ok", "ok"]
    assert ds["head_amplitude"].dims == ("drive_amplitude",)
    amp = ds["tail_amplitude"].values
    assert amp[1] > amp[0] > 0  # a larger prescribed curvature bends the tail further


def test_sweep_spec_errors_name_the_key():
    bad = {**GRID, "parameters": {"body.damping": {"values": [25.0, -1.0]}}}
    with pytest.raises(ag.ConfigError, match=r"body\.damping"):
        ag.sweep.spec(bad)


def test_report_has_description_every_point_units_and_log_axes(tmp_path):
    spec, out = _directory(tmp_path, GRID, fail=(3,))
    text = sweep_report(out, ["swim_speed"]).read_text()
    lines = text.splitlines()
    assert lines[0].startswith("# Sweep") and GRID["description"] in lines[2]
    head = next(line for line in lines if line.startswith("| point |"))
    assert "body.young_modulus E (Pa)" in head and "swim_speed (BL/s)" in head
    rows = [line for line in lines[lines.index(head) + 2 :] if line.startswith("| ")]
    assert len(rows) == 6
    marks = [r.rsplit("|", 2)[1].strip() for r in rows]
    assert marks == [
        "○ not steady",
        "✓ steady",
        "○ not steady",
        "✗ failed",
        "○ not steady",
        "✓ steady",
    ]
    assert axis_label("metric.wave_speed_ratio") == "wave_speed_ratio (dimensionless)"
    assert _log_spaced(spec, "body.young_modulus")  # 500, 1000, 2000
    assert not _log_spaced(spec, "body.damping")  # two values: no evidence either way
    lin = ag.sweep.spec({**GRID, "parameters": {"body.damping": {"values": [10.0, 20.0, 30.0]}}})
    assert not _log_spaced(lin, "body.damping")


def test_response_figure_axes_have_units_and_a_log_axis(tmp_path):
    from anguilliform.viz.sweep import plot_response

    spec, out = _directory(tmp_path, GRID)
    flat = xr.load_dataset(out / "results.nc", engine="h5netcdf")
    params = list(spec.parameters)
    labels = {k: axis_label(k) for k in [*params, "metric.swim_speed"]}
    fig = plot_response(
        flat, params, "swim_speed", design="grid", log_params=params[:1], labels=labels
    )
    heat, lines = fig.axes[:2]
    assert heat.get_xlabel() == "body.young_modulus E (Pa)"
    assert heat.get_ylabel() == "body.damping γ̄ (N s/m^2)"
    assert lines.get_ylabel() == "swim_speed (BL/s)" and lines.get_xscale() == "log"


@pytest.fixture(scope="module")
def run():
    return ag.simulate(ag.load_config("control", {"simulation.t_end": 2.0}))


@pytest.mark.parametrize("name", ["snapshots", "waves", "muscles", "phase", "path"])
def test_plot_helpers_return_labelled_figures(run, name):
    fig = getattr(run.plot, name)()
    assert isinstance(fig, Figure)
    for ax in fig.axes:
        assert ax.get_ylabel(), f"{name}: an axis without a y label"
    assert any(ax.get_xlabel() for ax in fig.axes), f"{name}: no x label"
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_plot_refuses_what_the_run_lacks():
    res = ag.simulate(ag.load_config("prescribed", {"simulation.t_end": 1.0}))
    with pytest.raises(ValueError, match="no muscles"):
        res.plot.muscles()


def test_public_names_are_documented_and_import_is_cheap():
    for name in ag.__all__:
        obj = getattr(ag, name)
        if callable(obj) or isinstance(obj, type(ag)):
            assert (obj.__doc__ or "").strip(), f"anguilliform.{name} has no docstring"
    code = "import sys, anguilliform; print(sorted({'numba', 'xarray', 'matplotlib'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
