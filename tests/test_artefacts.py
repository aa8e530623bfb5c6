"""Outputs that say what they are (mode, provenance), exit codes a script can
trust (3: some runs failed; 2: refused, one line), the sweep directory lock, and validated
configuration changes from Python."""

import json
import os
import re
import subprocess
import sys
import textwrap

import pytest
import xarray as xr
from typer.testing import CliRunner

from anguilliform import ConfigError, driver, load_config, simulate
from anguilliform._io import directory_lock
from anguilliform._version import config_hash, lock_hash, provenance
from anguilliform.cli import app
from anguilliform.experiments.sweep import load_sweep, point_key

TINY = """
base = "prescribed"
design = "points"
[fixed]
"simulation.t_end" = 1.0
"simulation.n_links" = 8
[[points]]
"body.damping" = 25.0
[[points]]
"body.damping" = 50.0
"simulation.max_steps" = 1
"""


def _cli(*args):
    return CliRunner().invoke(app, [str(a) for a in args], env={"COLUMNS": "200"})


def _one_line(r) -> str:
    assert "Traceback" not in r.output, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]


# ---- provenance ---------------------------------------------------------------------------------


def test_provenance_hashes_the_configuration_and_the_lock(tmp_path, monkeypatch):
    cfg = load_config("control")
    p = provenance(cfg)
    assert list(p) == ["anguilliform_version", "config_hash", "lock_hash"]
    assert (
        p["config_hash"]
        == config_hash(cfg.to_toml())
        != provenance(cfg.replace("body.taper", 0.5))["config_hash"]
    )
    assert provenance(cfg.to_toml()) == p and provenance()["config_hash"] is None
    # one mechanism: a sweep point's key is the start of its configuration's hash
    assert point_key(cfg.to_toml()) == p["config_hash"][:20]
    import anguilliform._version as v

    lock = tmp_path / "requirements.lock"
    monkeypatch.setattr(v, "LOCK_FILE", lock)
    lock_hash.cache_clear()
    assert lock_hash() is None  # no file: null
    lock_hash.cache_clear()
    lock.write_text("numpy==2.0.0 --hash=sha256:00\n")
    import hashlib

    assert lock_hash() == hashlib.sha256(lock.read_bytes()).hexdigest()
    lock_hash.cache_clear()


def test_run_json_and_result_file_carry_the_provenance(tmp_path):
    out = tmp_path / "p.nc"
    r = _cli("run", "prescribed", "--t-end", "1", "--n-links", "8", "-o", out, "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    cfg = load_config("prescribed", {"simulation.t_end": 1.0, "simulation.n_links": 8})
    assert doc["config_hash"] == config_hash(cfg.to_toml()) and "lock_hash" in doc
    assert "anguilliform_version" in doc and "wave_speed_ratio" in doc
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds.attrs["config_hash"] == doc["config_hash"]


# ---- run --overwrite ----------------------------------------------------------------------------


def test_run_refuses_to_replace_its_default_output_without_overwrite(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "prescribed.nc").write_text("a 10-s result")
    monkeypatch.setattr(driver, "simulate", lambda *a, **k: pytest.fail("work started"))
    r = _cli("run", "prescribed", "--t-end", "1", "--n-links", "8")
    assert r.exit_code == 2
    assert "'prescribed.nc' exists" in _one_line(r) and "--overwrite" in r.stderr
    assert (tmp_path / "prescribed.nc").read_text() == "a 10-s result"
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    r = _cli("run", "prescribed", "--t-end", "1", "--n-links", "8", "--overwrite")
    assert r.exit_code == 0, r.output
    assert (
        xr.open_dataset(tmp_path / "prescribed.nc", engine="h5netcdf").attrs["name"] == "prescribed"
    )
    r = _cli("run", "prescribed", "--t-end", "1", "--n-links", "8", "-o", "prescribed.nc")
    assert r.exit_code == 0, r.output  # an explicit -o names the file to write


# ---- sweeps -------------------------------------------------------------------------------------


def test_sweep_with_a_failed_point_writes_everything_and_exits_3(tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY)
    out = tmp_path / "s"
    r = _cli("sweep", spec, "-o", out, "--jobs", "1")
    assert r.exit_code == 3, r.output
    assert "1 of 2 points failed" in _one_line(r)
    t = xr.load_dataset(out / "results.nc", engine="h5netcdf")
    assert sorted(t.status.values.tolist()) == ["failed", "ok"]
    record = json.loads((out / "spec.json").read_text())
    base = load_sweep(spec)
    assert record["config_hash"] == provenance(load_config("prescribed", base.fixed))["config_hash"]
    assert (
        "lock_hash" in record and t.attrs["anguilliform_version"] == record["anguilliform_version"]
    )
    rows = [json.loads(x) for x in (out / "journal.jsonl").read_text().splitlines()]
    hashes = dict(zip(base.resolve()[1], base.config_hashes(), strict=True))
    assert all(row["config_hash"] == hashes[row["key"]] and "lock_hash" in row for row in rows)
    # the lock is released when the sweep ends: a rerun resumes (nothing to do), still exit 3
    r = _cli("sweep", spec, "-o", out, "--jobs", "1")
    assert r.exit_code == 3 and "0 computed now" in r.stdout


def test_a_second_sweep_into_a_locked_directory_is_refused_with_the_holders_pid(tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY)
    out = tmp_path / "s"
    out.mkdir()
    with directory_lock(out):  # this process holds it, as a running sweep would
        r = _cli("sweep", spec, "-o", out, "--jobs", "1")
    assert r.exit_code == 2
    line = _one_line(r)
    assert f"in use by another process (pid {os.getpid()}" in line, line
    assert not (out / "journal.jsonl").exists() and not (out / "spec.json").exists()


def test_the_lock_is_held_across_processes(tmp_path):
    out = tmp_path / "s"
    out.mkdir()
    holder = textwrap.dedent(f"""
        import sys, time
        from anguilliform._io import directory_lock
        with directory_lock({str(out)!r}):
            print("held", flush=True)
            sys.stdin.read()
    """)
    p = subprocess.Popen(
        [sys.executable, "-c", holder], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert p.stdout.readline().strip() == "held"
        from anguilliform._io import DirectoryLocked

        with pytest.raises(DirectoryLocked) as exc:
            with directory_lock(out):
                pass
        assert exc.value.pid == p.pid
    finally:
        p.stdin.close()
        p.wait(timeout=30)
        p.stdout.close()
    with directory_lock(out):  # released when its holder ended
        pass


def test_unwritable_sweep_directory_is_one_line_exit_2(tmp_path, monkeypatch):
    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY)
    import anguilliform.experiments.sweep.run as run

    def read_only(path, text):
        raise OSError(30, "Read-only file system", str(path.parent / f".{path.name}.1.tmp"))

    monkeypatch.setattr(run, "write_text_atomic", read_only)
    r = _cli("sweep", spec, "-o", tmp_path / "ro", "--jobs", "1")
    assert r.exit_code == 2
    line = " ".join(r.stderr.split())
    _one_line(r)
    assert re.search(r"cannot write '.*\.spec\.json\.1\.tmp' \(Read-only file system\)", line), line


def test_plot_to_an_unwritable_path_is_one_line_exit_2(tmp_path):
    res = tmp_path / "p.nc"
    simulate(
        load_config("prescribed", {"simulation.t_end": 1.0, "simulation.n_links": 8}), output=res
    )
    for target in ("/proc/p.png", "/dev/null/p.png"):
        r = _cli("plot", res, "-o", target)
        assert r.exit_code == 2, r.output
        assert target in _one_line(r)


# ---- validated changes from Python --------------------------------------------------------------


def test_replace_takes_a_key_and_value_or_a_mapping_and_validates():
    cfg = load_config("control")
    assert cfg.replace("body.damping", 30.0).body.damping == 30.0
    two = cfg.replace({"body.damping": 30.0, "body.taper": 0.5})
    assert (two.body.damping, two.body.taper) == (30.0, 0.5)
    with pytest.raises(ConfigError) as by_key:
        cfg.replace("body.damping", -5.0)
    with pytest.raises(ConfigError) as by_map:
        cfg.replace({"body.damping": -5.0})
    assert str(by_key.value) == str(by_map.value)
    assert "body.damping = -5.0" in str(by_key.value) and "greater than or equal to 0" in str(
        by_key.value
    )
    with pytest.raises(TypeError):
        cfg.replace("body.damping")


def test_model_copy_cannot_make_an_invalid_configuration():
    cfg = load_config("control")
    with pytest.raises(ConfigError) as by_replace:
        cfg.replace("body.damping", -5.0)
    expected = str(by_replace.value)
    attempts = [
        lambda: cfg.model_copy(update={"body": cfg.body.model_copy(update={"damping": -5.0})}),
        lambda: cfg.body.model_copy(update={"damping": -5.0}),
        lambda: cfg.model_copy(update={"body": {"damping": -5.0}}),
    ]
    for attempt in attempts:
        with pytest.raises(ConfigError) as exc:
            attempt()
        assert str(exc.value) == expected
    with pytest.raises(ConfigError, match="not a number"):
        cfg.simulation.model_copy(update={"t_end": float("nan")})
    ok = cfg.model_copy(update={"body": {"damping": 30.0}})
    assert ok == cfg.replace("body.damping", 30.0) and ok.body.taper == cfg.body.taper
    assert cfg.model_copy() == cfg
