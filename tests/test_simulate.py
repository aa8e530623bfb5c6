"""Simulation plumbing: errors, partial results, outputs, CLI."""

import json

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from anguilliform import SimulationError, load_config, open_result, simulate
from anguilliform.cli import app
from anguilliform.model import rhs as _kernels


def test_non_finite_state_stops_with_time_and_quantity(tmp_path, monkeypatch):
    orig = _kernels.rhs_kernel

    def poisoned(t, y, *args):
        dy = orig(t, y, *args)
        if t > 0.55:
            dy[5] = np.nan  # d(phi_4)/dt
        return dy

    monkeypatch.setattr(_kernels, "rhs_kernel", poisoned)
    cfg = load_config("prescribed", {"simulation.t_end": 1.0, "simulation.method": "RK45"})
    out = tmp_path / "run.nc"
    with pytest.raises(SimulationError) as info:
        simulate(cfg, output=out)
    err = info.value
    assert err.time == pytest.approx(0.55, abs=0.02)
    assert "phi[link 4]" in err.quantity
    assert "t = 0.55" in str(err)
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds.attrs["status"] == -1
    assert 0.4 < float(ds.time[-1]) <= 0.55
    assert np.isfinite(ds.phi.values).all()
    ds.close()


def test_result_file_roundtrip_and_attrs(tmp_path):
    cfg = load_config("prescribed", {"simulation.t_end": 1.0})
    res = simulate(cfg)
    path = res.to_netcdf(tmp_path / "p.nc")
    again = open_result(path)
    assert again.config == cfg
    m1, m2 = res.metrics(), again.metrics()
    for k, v in m1.items():
        if isinstance(v, float):
            assert m2[k] == pytest.approx(v, rel=1e-12)
    ds = xr.open_dataset(path, engine="h5netcdf")
    for var in ("x", "y", "phi", "curvature", "com_x", "com_y"):
        assert var in ds
    assert set(ds.dims) >= {"time", "link", "joint"}
    assert ds.attrs["anguilliform_version"]
    assert "[body]" in ds.attrs["config"]
    assert ds.attrs["nfev"] > 0
    ds.close()


def test_cli_run_json_and_plot(tmp_path):
    runner = CliRunner()
    out = tmp_path / "p.nc"
    r = runner.invoke(
        app, ["run", "prescribed", "--t-end", "1", "-o", str(out), "--json", "--plot"]
    )
    assert r.exit_code == 0, r.output
    metrics = json.loads(r.stdout.strip().splitlines()[-1])
    assert metrics["n_links"] == 21 and metrics["simulated_time_s"] == 1.0
    assert out.exists() and out.with_suffix(".png").exists()
    png = tmp_path / "snap.png"
    r = runner.invoke(app, ["plot", str(out), "--snapshots", "-o", str(png)])
    assert r.exit_code == 0, r.output
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "args, words",
    [
        (["--set", "body.taper=1.5"], ["body.taper", "1.5", "less than 1"]),
        (["--set", "fluid.viscosity=-1"], ["fluid.viscosity", "-1", "greater than or equal to 0"]),
        (["--n-links", "1"], ["simulation.n_links", "1", "greater than or equal to 2"]),
        (["--set", "body.colour=3"], ["body.colour", "unknown key"]),
    ],
)
def test_cli_rejects_bad_input_with_status_2(tmp_path, args, words):
    runner = CliRunner()
    r = runner.invoke(app, ["run", "prescribed", "-o", str(tmp_path / "x.nc"), *args])
    assert r.exit_code == 2
    for w in words:
        assert w in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "x.nc").exists()


def test_a_run_analyses_its_waves_and_work_once(monkeypatch):
    """The per-joint arrays and the metrics share one analysis: a run (every sweep point) does the
    wave analysis and the muscle work once, and Result.metrics() reuses them."""
    import anguilliform.analysis.metrics as am

    calls = {"waves": 0, "work": 0}
    waves, work = am.wave_analysis, am.muscle_work

    def counted(key, fn):
        def wrapper(*a, **k):
            calls[key] += 1
            return fn(*a, **k)

        return wrapper

    monkeypatch.setattr(am, "wave_analysis", counted("waves", waves))
    monkeypatch.setattr(am, "muscle_work", counted("work", work))
    res = simulate(load_config("control", {"simulation.t_end": 2.0, "simulation.n_links": 21}))
    first = res.metrics()
    assert res.metrics() == first
    assert calls == {"waves": 1, "work": 1}
    first["swim_speed"] = -1.0  # the caller's copy: the result's metrics are not changed
    assert res.metrics()["swim_speed"] > 0
    assert "work_per_joint" in res.dataset and "phase_lag" in res.dataset
    again = am.compute_metrics(res.dataset, res.config)  # from the dataset alone: the same
    assert {k: v for k, v in again.items() if k != "wall_time_s"} == {
        k: v for k, v in res.metrics().items() if k != "wall_time_s"
    }


def test_the_reference_oracle_is_not_imported_on_the_production_path():
    import subprocess
    import sys

    code = (
        "import sys, anguilliform, anguilliform.cli, anguilliform.experiments.sweep; "
        "sys.exit('anguilliform.numerics.reference' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_the_public_names_are_the_drivers():
    import anguilliform
    from anguilliform import driver
    from anguilliform.driver import dataset, errors, netcdf, result, simulation

    assert anguilliform.simulate is driver.simulate is simulation.simulate
    assert anguilliform.Result is driver.Result is result.Result
    assert anguilliform.open_result is result.open_result
    assert anguilliform.SimulationError is errors.SimulationError
    assert anguilliform.SimulationInterrupted is errors.SimulationInterrupted
    assert driver.build_dataset is dataset.build_dataset
    assert driver.cf_global_attributes is dataset.cf_global_attributes
    assert driver.output_size is netcdf.output_size
    assert driver.STEP_CAP is errors.STEP_CAP


def test_importing_the_package_leaves_the_kernel_cache_alone():
    """The stale-kernel check is the driver's (and the command line's) first act, not an import's."""
    import subprocess
    import sys

    code = (
        "import sys, anguilliform, anguilliform.cli, anguilliform.experiments.sweep; "
        "from anguilliform.numerics.kernel_cache import drop_stale_kernels; "
        "sys.exit(drop_stale_kernels.cache_info().misses)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
