"""Sweeps: designs, local and Dask execution, faults, resume, Sobol' wiring (issue 7)."""

import math
import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from anguilliform import ConfigError
from anguilliform.sweep import SweepSpec, load_sweep, run_point, run_sweep, sobol_indices

GRID = """
base = "prescribed"
design = "grid"
[fixed]
"simulation.t_end" = 1.0
"simulation.n_links" = 8
[parameters]
"drive.amplitude" = { values = [8.0, 16.0] }
"body.damping" = { values = [25.0, 50.0] }
"""


def _spec(tmp_path: Path, text: str = GRID, name: str = "g.toml") -> SweepSpec:
    p = tmp_path / name
    p.write_text(text)
    return load_sweep(p)


def _table(out: Path) -> xr.Dataset:
    return xr.load_dataset(out / "results.nc", engine="h5netcdf")


def killer(base, overrides, keep=None):
    """Kills its worker process for one point (a segfault stand-in)."""
    if overrides["drive.amplitude"] == 8.0 and overrides["body.damping"] == 50.0:
        os._exit(3)
    return run_point(base, overrides, keep)


def test_ishigami_indices_match_known_values():
    spec = SweepSpec("ishigami", "control", "sobol",
                     {f"x{i}": {"low": -math.pi, "high": math.pi} for i in (1, 2, 3)},
                     samples=2048, seed=7)  # fmt: skip
    x = np.array([[p[f"x{i}"] for i in (1, 2, 3)] for p in spec.points()])
    y = np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])
    idx = sobol_indices(spec.problem(), y, seed=7)
    np.testing.assert_allclose(idx["S1"], [0.3139, 0.4424, 0.0], atol=0.04)
    np.testing.assert_allclose(idx["ST"], [0.5576, 0.4424, 0.2437], atol=0.04)


def test_designs_are_deterministic_and_in_range(tmp_path):
    text = GRID.replace('design = "grid"', 'design = "lhs"\nsamples = 10\nseed = 3').replace(
        '{ values = [8.0, 16.0] }', '{ low = 5.0, high = 20.0, scale = "log" }').replace(
        '{ values = [25.0, 50.0] }', '{ low = 10.0, high = 60.0 }')  # fmt: skip
    a, b = _spec(tmp_path, text).points(), _spec(tmp_path, text).points()
    assert a == b and len(a) == 10
    amp = np.array([p["drive.amplitude"] for p in a])
    assert amp.min() >= 5 and amp.max() <= 20
    # Latin hypercube: one sample in each of the 10 equal-probability strata of log amplitude
    strata = np.floor(10 * np.log(amp / 5) / np.log(4)).astype(int)
    assert sorted(strata) == list(range(10))


def test_invalid_sweep_rejected_before_work(tmp_path):
    with pytest.raises(ConfigError, match=r"body\.dampng"):
        _spec(tmp_path, GRID.replace('"body.damping"', '"body.dampng"'))
    with pytest.raises(ConfigError, match="design = 'cube'"):
        _spec(tmp_path, GRID.replace('design = "grid"', 'design = "cube"'))


def test_local_and_dask_give_the_same_table(tmp_path):
    from distributed import Client, LocalCluster

    spec = _spec(tmp_path)
    c1 = run_sweep(spec, tmp_path / "local", jobs=2, progress=False)
    assert c1 == {"total": 4, "done": 4, "ok": 4, "failed": 0, "computed": 4}
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cl,
        Client(cl) as client,
    ):
        c2 = run_sweep(spec, tmp_path / "dask", scheduler=client, progress=False)
    assert c2 == c1
    a, b = _table(tmp_path / "local"), _table(tmp_path / "dask")
    for v in a.data_vars:
        if "wall_time" not in v:
            np.testing.assert_array_equal(a[v].values, b[v].values)
    assert float(a["metric.swim_speed"].min()) > 0


def test_failures_are_recorded_and_the_sweep_goes_on(tmp_path):
    spec = _spec(tmp_path)
    out = tmp_path / "kill"
    c = run_sweep(spec, out, jobs=2, progress=False, runner=killer)
    assert c["done"] == 4 and c["ok"] == 3 and c["failed"] == 1
    t = _table(out)
    bad = t.status.values != "ok"
    assert "worker process died" in str(t.error.values[bad][0])
    assert np.isfinite(t["metric.swim_speed"].values[~bad]).all()


def test_run_that_raises_is_recorded(tmp_path):
    res = run_point("prescribed", {"simulation.t_end": 1.0, "simulation.n_links": 1})
    assert res["status"] == "failed" and "simulation.n_links" in res["error"]


def test_resume_computes_only_missing_points(tmp_path):
    out = tmp_path / "res"
    half = GRID.replace("[25.0, 50.0]", "[25.0]")
    c1 = run_sweep(_spec(tmp_path, half, "half.toml"), out, jobs=1, progress=False)
    assert c1["computed"] == 2
    c2 = run_sweep(_spec(tmp_path), out, jobs=1, progress=False)
    assert c2["computed"] == 2 and c2["done"] == 4
    # a crash mid-write leaves a torn last line: that run is redone, nothing else
    journal = out / "journal.jsonl"
    lines = journal.read_text().splitlines()
    journal.write_text("\n".join(lines[:-1]) + "\n" + lines[-1][: len(lines[-1]) // 2])
    c3 = run_sweep(_spec(tmp_path), out, jobs=1, progress=False)
    assert c3["computed"] == 1 and c3["done"] == 4
