"""Never silently wrong, never hung, never a traceback: non-finite input, step cap,
interrupts, user errors through the CLI, and outputs that say what they are (CF, units)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from anguilliform import (
    Config,
    ConfigError,
    SimulationError,
    SimulationInterrupted,
    driver,
    load_config,
    open_result,
    simulate,
)
from anguilliform.cli import app
from anguilliform.driver import loop


def _float_fields():
    for section, info in Config.model_fields.items():
        model = info.annotation
        for name, f in getattr(model, "model_fields", {}).items():
            if f.annotation in (float, float | None):
                yield f"{section}.{name}"


@pytest.mark.parametrize("key", list(_float_fields()))
@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf")])
def test_every_float_field_refuses_non_finite(key, value):
    if key == "simulation.max_step" and value == float("inf"):
        assert load_config("prescribed", {key: value}).simulation.max_step == float("inf")
        return
    with pytest.raises(ConfigError) as info:
        load_config("cpg", {key: value})
    msg = str(info.value)
    assert "\n" not in msg
    assert f"{key} = {value!r}" in msg
    assert ("not a number" if np.isnan(value) else "not finite") in msg
    assert "allowed:" in msg


def test_extends_is_relative_to_the_including_file(tmp_path: Path, monkeypatch):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mine.toml").write_text('extends = "prescribed"\n[body]\ntaper = 0.3\n')
    (tmp_path / "top.toml").write_text('extends = "sub/mine.toml"\n[simulation]\nt_end = 2.0\n')
    monkeypatch.chdir("/")
    c = load_config(tmp_path / "top.toml")
    assert (c.body.taper, c.simulation.t_end, c.drive.kind) == (0.3, 2.0, "prescribed")


# ---- bad input through the CLI: exit 2, one line naming the key or file, nothing written ------

TOML_BAD = "[body\ntaper = 0.3\n"
TOML_DUP = "[body]\ntaper = 0.3\ntaper = 0.4\n"
TOML_EXT = 'extends = "sub/missing.toml"\n'

CASES = [
    # (id, args, words expected in the message); {tmp} is the test's directory
    (
        "feedback_gain nan",
        ["cpg", "--set", "cpg.feedback_gain=nan"],
        ["cpg.feedback_gain = nan", "not a number"],
    ),
    (
        "feedback_gain inf",
        ["cpg", "--set", "cpg.feedback_gain=inf"],
        ["cpg.feedback_gain = inf", "not finite"],
    ),
    (
        "phase_bias nan",
        ["cpg", "--set", "cpg.phase_bias=nan"],
        ["cpg.phase_bias = nan", "not a number"],
    ),
    (
        "young_modulus inf dopri5",
        ["prescribed", "--set", "body.young_modulus=inf", "--set", "simulation.method=dopri5"],
        ["body.young_modulus = inf", "young_modulus >= 0"],
    ),
    (
        "young_modulus inf",
        ["control", "--set", "body.young_modulus=inf"],
        ["body.young_modulus = inf"],
    ),
    (
        "damping inf",
        ["control", "--set", "body.damping=inf"],
        ["body.damping = inf", "damping >= 0"],
    ),
    (
        "density inf",
        ["control", "--set", "body.density=inf"],
        ["body.density = inf", "density > 0"],
    ),
    ("viscosity inf", ["control", "--set", "fluid.viscosity=inf"], ["fluid.viscosity = inf"]),
    (
        "force_density inf",
        ["control", "--set", "muscle.force_density=inf"],
        ["muscle.force_density = inf"],
    ),
    (
        "amplitude nan",
        ["prescribed", "--set", "drive.amplitude=nan"],
        ["drive.amplitude = nan", "not a number"],
    ),
    (
        "constant_alpha inf",
        ["control", "--set", "muscle.constant_alpha=inf"],
        ["muscle.constant_alpha = inf"],
    ),
    (
        "t_end nan",
        ["prescribed", "--t-end", "nan"],
        ["simulation.t_end = nan", "not a number", "0 < t_end <= 100000"],
    ),
    (
        "max_step nan",
        ["prescribed", "--set", "simulation.max_step=nan"],
        ["simulation.max_step = nan", "not a number"],
    ),
    (
        "rhs not finite at t0",
        ["prescribed", "--set", "body.young_modulus=1e308"],
        ["initial rate of change", "not finite"],
    ),
    ("malformed TOML", ["{tmp}/bad.toml"], ["bad.toml", "invalid TOML", "line 1"]),
    ("duplicate TOML key", ["{tmp}/dup.toml"], ["dup.toml", "invalid TOML", "line 3"]),
    ("extends missing", ["{tmp}/ext.toml"], ["sub/missing.toml"]),
    (
        "output parent is a file",
        ["prescribed", "-o", "{tmp}/bad.toml/x.nc"],
        ["--output", "not a directory"],
    ),
    ("output is a directory", ["prescribed", "-o", "{tmp}"], ["--output", "is a directory"]),
    ("output in /proc", ["prescribed", "-o", "/proc/x.nc"], ["--output", "cannot write"]),
]


def _files(tmp: Path) -> set[str]:
    return {p.name for p in tmp.rglob("*") if p.suffix in (".nc", ".png", ".gif", ".mp4")}


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, monkeypatch, case):
    _, args, words = case
    (tmp_path / "bad.toml").write_text(TOML_BAD)
    (tmp_path / "dup.toml").write_text(TOML_DUP)
    (tmp_path / "ext.toml").write_text(TOML_EXT)
    monkeypatch.chdir(tmp_path)
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if "-o" not in args:
        args += ["-o", str(tmp_path / "x.nc")]
    t0 = time.perf_counter()
    r = CliRunner().invoke(app, ["run", *args])
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    for w in words:
        assert w in lines[0]
    assert "Traceback" not in r.stderr
    assert _files(tmp_path) == set()
    assert time.perf_counter() - t0 < 60


@pytest.fixture(scope="module")
def result_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("res") / "p.nc"
    simulate(load_config("prescribed", {"simulation.t_end": 1.0}), output=path)
    return path


@pytest.mark.parametrize("command", ["animate", "plot"])
@pytest.mark.parametrize("kind", ["text", "truncated"])
def test_unreadable_result_file_is_one_line(tmp_path, result_file, command, kind):
    bad = tmp_path / "bad.nc"
    if kind == "text":
        bad.write_text("not a netcdf file\n")
    else:
        bad.write_bytes(result_file.read_bytes()[:20000])
    r = CliRunner().invoke(app, [command, str(bad), "-o", str(tmp_path / "a.gif")])
    assert r.exit_code == 2
    assert len(r.stderr.strip().splitlines()) == 1 and str(bad) in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "a.gif").exists()


def test_animate_mp4_without_ffmpeg_refused_before_rendering(tmp_path, result_file, monkeypatch):
    import anguilliform.cli.figures as cli
    import anguilliform.viz.plotting as plotting

    monkeypatch.setattr(cli, "_mp4_writer", lambda: False)
    monkeypatch.setattr(plotting, "animate", lambda *a, **k: pytest.fail("rendered"))
    r = CliRunner().invoke(app, ["animate", str(result_file), "-o", str(tmp_path / "x.mp4")])
    assert r.exit_code == 2 and "ffmpeg" in r.stderr and "x.mp4" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_version_and_flags_in_help():
    from anguilliform import __version__

    r = CliRunner().invoke(app, ["--version"])
    assert r.exit_code == 0 and r.stdout.strip() == f"anguilliform {__version__}"
    r = CliRunner().invoke(app, ["run", "--help"], env={"COLUMNS": "200"})
    line = next(ln for ln in r.stdout.splitlines() if "--json" in ln)
    assert "<bool>" not in line
    assert "maximum" in r.stdout and "--plot" in r.stdout


def test_calibrate_prints_the_set_to_use(monkeypatch):
    import anguilliform.experiments.calibrate as cal

    fake = cal.CalibrationResult(
        16.5, {"wave_speed_ratio": 0.78, "swim_speed": 0.4, "slip": 0.5}, [(16.5, 0.78)]
    )
    monkeypatch.setattr(cal, "calibrate", lambda *a, **kw: fake)
    r = CliRunner().invoke(app, ["calibrate"])
    assert r.exit_code == 0, r.output
    assert "--set muscle.curvature_gain=16.5" in r.stdout


# ---- outputs ------------------------------------------------------------------------------------


def test_run_writes_only_what_it_says_and_json_has_units(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(app, ["run", "prescribed", "--t-end", "1", "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout.strip().splitlines()[-1])
    assert data["units"]["swim_speed"] == "BL/s" and data["units"]["wave_speed_ratio"] == "1"
    assert isinstance(data["wave_speed_ratio"], float)
    provenance = {"anguilliform_version", "config_hash", "lock_hash"}  # first, then the metrics
    assert list(data)[:3] == sorted(provenance) and data["config_hash"]
    assert set(data["units"]) == set(data) - {"units"} - provenance
    assert _files(tmp_path) == {"prescribed.nc"}  # the documented default, no PNG
    assert "wrote prescribed.nc" in r.stderr
    r = CliRunner().invoke(app, ["run", "prescribed", "--t-end", "1", "-o", "b.nc", "--plot"])
    assert r.exit_code == 0, r.output
    assert "wrote b.nc" in r.stdout and "wrote b.png" in r.stdout and "BL/s" in r.stdout
    assert _files(tmp_path) == {"prescribed.nc", "b.nc", "b.png"}


def test_transient_metrics_warned_under_stop_steady(tmp_path):
    r = CliRunner().invoke(app, ["run", "control", "--t-end", "2", "-o", str(tmp_path / "c.nc")])
    assert r.exit_code == 0, r.output
    assert "transient" in r.stderr and "t_end = 2 s" in r.stderr


def test_large_output_warned_before_starting(tmp_path):
    args = ["run", "prescribed", "--t-end", "3000", "--set", "simulation.max_steps=1"]
    r = CliRunner().invoke(app, [*args, "-o", str(tmp_path / "big.nc")])
    assert "MB" in r.stderr and "simulation.output_interval" in r.stderr
    assert r.exit_code == 1 and "max_steps" in r.stderr  # stopped at once by the tiny cap
    assert driver.output_size(load_config("prescribed", {"simulation.t_end": 3000})) > 2e8


UNITS_BANNED = ("per", "cycle", "BL")


def _check_cf(path: Path) -> xr.Dataset:
    """A hand-written CF check: global attributes, long_name everywhere, UDUNITS-valid units."""
    import cf_units

    ds = xr.load_dataset(path, engine="h5netcdf")
    for key in ("Conventions", "title", "history", "source", "references"):
        assert ds.attrs.get(key), f"{path.name}: no global {key}"
    assert ds.attrs["Conventions"] == "CF-1.10"
    for var in [*ds.data_vars, *ds.coords]:
        attrs = ds[var].attrs
        assert attrs.get("long_name"), f"{path.name}: {var} has no long_name"
        if "units" in attrs:
            assert not any(b in attrs["units"] for b in UNITS_BANNED), (var, attrs["units"])
            cf_units.Unit(attrs["units"])  # UDUNITS-valid, or raises
        else:  # only labels, flags and integer indices may go without units
            assert ds[var].dtype.kind in "iuUSO" or "flag_values" in attrs, f"{var}: no units"
    return ds


def test_netcdf_follows_cf_conventions(tmp_path):
    import cf_xarray  # noqa: F401  (registers the .cf accessor)

    for name in ("prescribed", "cpg"):
        path = tmp_path / f"{name}.nc"
        simulate(load_config(name, {"simulation.t_end": 1.0}), output=path)
        ds = _check_cf(path)
        assert ds.cf["T"].name == "time" and ds.cf["time"].attrs["units"] == "s"
        assert json.loads(ds.attrs["metric_units"])["swim_speed"] == "BL/s"
        m = open_result(path).metrics()
        assert ds.attrs["metric_wave_speed_ratio"] == pytest.approx(
            m["wave_speed_ratio"], rel=1e-12
        )
        assert ds.attrs["metric_n_links"] == 21


def test_muscle_protocol_files_follow_cf_conventions(tmp_path):
    out = tmp_path / "sine.nc"
    r = CliRunner().invoke(app, ["muscle", "sine", "-o", str(out)])
    assert r.exit_code == 0, r.output
    _check_cf(out)


# ---- step cap and exact chunking -----------------------------------------------------------------


@pytest.mark.parametrize("method", ["dopri5", "rkc", "RK45"])
def test_step_cap_stops_with_status_and_partial_result(tmp_path, method):
    cfg = load_config(
        "prescribed",
        {"simulation.t_end": 1.0, "simulation.max_steps": 20, "simulation.method": method},
    )
    out = tmp_path / "cap.nc"
    t0 = time.perf_counter()
    with pytest.raises(SimulationError, match=r"simulation\.max_steps = 20") as info:
        simulate(cfg, output=out)
    assert time.perf_counter() - t0 < 300  # generous: a cold numba cache compiles first
    assert info.value.partial is not None and info.value.partial.status == driver.STEP_CAP
    res = open_result(out)
    assert res.status == driver.STEP_CAP and "max_steps" in res.message


def test_step_cap_through_the_cli_exit_1_with_partial(tmp_path):
    out = tmp_path / "cap.nc"
    r = CliRunner().invoke(
        app, ["run", "prescribed", "--set", "simulation.max_steps=10", "-o", str(out)]
    )
    assert r.exit_code == 1
    assert "simulation.max_steps = 10" in r.stderr and "partial result written" in r.stderr
    assert "Traceback" not in r.stderr
    assert open_result(out).status == driver.STEP_CAP


@pytest.mark.parametrize("preset, method", [("prescribed", "dopri5"), ("stiff", "rkc")])
def test_chunked_integration_is_exact(monkeypatch, preset, method):
    cfg = load_config(
        preset, {"simulation.t_end": 1.0, "simulation.method": method, "simulation.stop": "t_end"}
    )
    ref = simulate(cfg).dataset
    monkeypatch.setattr(loop, "_CHUNK_STEPS", 3)  # resume after every 3 step attempts
    again = simulate(cfg).dataset
    assert again.attrs["nfev"] > ref.attrs["nfev"]  # really resumed (one evaluation per resume)
    np.testing.assert_array_equal(again["phi"].values, ref["phi"].values)
    np.testing.assert_array_equal(again["com_x"].values, ref["com_x"].values)


def test_compiled_integrators_return_on_a_nan_step():
    from anguilliform import Swimmer
    from anguilliform.numerics.integrate import Options, Status, dopri5, rkc

    sw = Swimmer.from_config(load_config("prescribed"))
    y0 = sw.initial_state()
    args = sw.kernel_args(np.zeros(0))
    atol = sw.atol_vector()
    for stepper in (dopri5, rkc):
        opts = Options(1e-6, atol, np.nan, np.inf, 10**9)
        out = stepper(0.0, 1.0, y0, np.array([0.5, 1.0]), opts, np.zeros(y0.size + 2), args)
        assert out.status == Status.NON_FINITE and out.n_eval == 0


# ---- interrupts -----------------------------------------------------------------------------------


def test_library_interrupt_is_a_keyboard_interrupt_with_partial(tmp_path, monkeypatch):
    """SIGINT arrives during the run: sent from the run's own loop once it has stored 5 s of
    samples (not a wall-clock timer: the integration can finish 500 s in under a second). The
    handler sets the flag, the loop stops at its next check, the partial result is written."""
    from anguilliform.driver import batched

    before = signal.getsignal(signal.SIGINT)
    keep, sent = batched._keep, []

    def keep_then_signal(run, *args):
        keep(run, *args)
        if run.t0 >= 5.0 and not sent:
            sent.append(run.t0)
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(batched, "_keep", keep_then_signal)
    cfg = load_config("prescribed", {"simulation.t_end": 500.0, "simulation.output_interval": 0.05})
    with pytest.raises(KeyboardInterrupt) as info:
        simulate(cfg, output=tmp_path / "i.nc")
    exc = info.value
    assert sent, "the run never reached 5 s"
    assert isinstance(exc, SimulationInterrupted) and not isinstance(exc, SimulationError)
    assert exc.signum == signal.SIGINT and sent[0] <= exc.time < 500
    assert exc.partial.status == driver.INTERRUPTED
    assert open_result(tmp_path / "i.nc").dataset["time"].values[-1] == pytest.approx(exc.time)
    assert signal.getsignal(signal.SIGINT) is before


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_cli_run_interrupted_writes_partial_and_exits_128_plus_signal(tmp_path, sig, code):
    out = tmp_path / "long.nc"
    cmd = [
        sys.executable,
        "-m",
        "anguilliform",
        "run",
        "prescribed",
        "--t-end",
        "2000",
        "-o",
        str(out),
    ]
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        # the size warning is printed just before simulate() starts: signal 2 s after it
        first = p.stderr.readline()
        assert "warning" in first, first
        time.sleep(2.0)
        p.send_signal(sig)
        _, rest = p.communicate(timeout=120)
    finally:
        p.kill()
    assert p.returncode == code, rest
    assert "Traceback" not in rest
    assert f"partial result written to {out}" in rest and "interrupted at t = " in rest
    res = open_result(out)
    assert res.status == driver.INTERRUPTED and 0 < float(res.dataset.time[-1]) < 2000
