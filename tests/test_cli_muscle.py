"""``anguilliform muscle ...``: what the protocols print and write (NetCDF with CF attributes,
CSV traces, PNG), checked against the library and against the definition of net work, and the
fit recovering a known parameter from synthetic traces."""

import re

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from anguilliform.cli import app
from anguilliform.experiments.protocols import isometric, read_traces, sine
from anguilliform.model.muscle import muscle_parameters

WIDE = {"COLUMNS": "200"}


def _invoke(args):
    return CliRunner().invoke(app, ["muscle", *map(str, args)], env=WIDE)


def _floats(pattern: str, text: str) -> list[float]:
    return [float(x) for x in re.findall(pattern, text)]


def test_isometric_prints_the_peak_and_writes_the_library_dataset(tmp_path):
    out = tmp_path / "sub" / "iso.nc"  # a missing directory is created
    r = _invoke(
        ["isometric", "--lengths", "2.6,2.8", "--tetanus", "0.2", "--duration", "0.4", "-o", out]
    )
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.parent.iterdir()) == ["iso.nc", "iso.png"]
    ds = xr.load_dataset(out, engine="h5netcdf")
    ref = isometric(muscle_parameters("sine"), [2.6, 2.8], tetanus=0.2, duration=0.4)
    np.testing.assert_array_equal(ds.stress.values, ref.stress.values)
    np.testing.assert_allclose(ds.length.values, [2.6e-3, 2.8e-3])  # held lengths in m
    assert ds.stress.attrs["units"] == "Pa" and ds.time.attrs["units"] == "s"
    assert ds.attrs["Conventions"] == "CF-1.10" and ds.attrs["protocol"] == "isometric"
    assert ds.attrs["title"] == "anguilliform muscle isometric"
    assert np.all(ds.velocity.values == 0.0)  # isometric: the length is held
    # the printed peak of each length is the maximum of its stress trace (mN/mm² = kPa)
    peaks = _floats(r"peak P = ([\d.]+) mN/mm²", r.stdout)
    times = _floats(r"at t = ([\d.]+) s", r.stdout)
    assert len(peaks) == 2
    for i in range(2):
        s = ds.stress.isel(length=i).values
        k = int(np.argmax(s))
        assert peaks[i] == pytest.approx(s[k] / 1e3, abs=0.005)
        assert times[i] == pytest.approx(float(ds.time[k]), abs=5e-4)
        assert 0.0 < times[i] < 0.4
    assert f"wrote {out}" in " ".join(r.stdout.split())


def test_sine_work_is_minus_the_loop_integral_of_the_csv_traces(tmp_path):
    stem = tmp_path / "s"
    r = _invoke(
        [
            "sine",
            "--phase",
            "0.1",
            "--phase",
            "0.6",
            "--amplitude",
            "0.1",
            "--frequency",
            "2",
            "--csv",
            "-o",
            stem,
        ]
    )
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.png", "s_0.csv", "s_1.csv"]
    printed = _floats(r"net work per cycle (-?[\d.]+) J/m²", r.stdout)
    ref = sine(muscle_parameters("sine"), [0.1, 0.6], amplitude_mm=0.1, frequency=2.0)
    np.testing.assert_allclose(printed, ref.work.values, atol=5e-4)
    traces = read_traces([tmp_path / "s_0.csv", tmp_path / "s_1.csv"])
    for tr, w in zip(traces, printed, strict=True):
        # W = -∮ P dL over the last of the 3 cycles (period 0.5 s), trapezoids in L
        last = tr.time >= 1.0 - 1e-12
        P, L = tr.stress[last], tr.length[last]
        assert np.ptp(L) == pytest.approx(2 * 0.1e-3, rel=1e-3)  # amplitude 0.1 mm
        loop = -np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(L))
        assert loop == pytest.approx(w, rel=5e-3, abs=1e-3)  # quadrature of the 1 ms samples
    assert printed[0] > 0 > printed[1]  # stimulated while shortening vs while lengthening


def test_workloop_reports_the_maximum_of_its_table(tmp_path):
    out = tmp_path / "wl.nc"
    r = _invoke(["workloop", "--n-phases", "4", "--loops", "0.25", "-o", out])
    assert r.exit_code == 0, r.output
    ds = xr.load_dataset(out, engine="h5netcdf")
    np.testing.assert_allclose(ds.phase.values, [0.0, 0.25, 0.5, 0.75])
    assert ds.work.attrs["units"] == "J/m^2"
    ((w, ph),) = re.findall(r"maximum net work (-?[\d.]+) J/m² at phase ([\d.]+)", r.stdout)
    best = int(np.argmax(ds.work.values))
    assert float(w) == pytest.approx(float(ds.work[best]), abs=5e-4)
    assert float(ph) == pytest.approx(float(ds.phase[best]))
    assert (tmp_path / "wl.png").exists()


def test_fit_recovers_the_rate_constant_of_synthetic_traces(tmp_path):
    stem = tmp_path / "t"
    r = _invoke(["sine", "--phase", "0.1", "--csv", "-o", stem])
    assert r.exit_code == 0, r.output
    png = tmp_path / "fit.png"
    r = _invoke(["fit", tmp_path / "t_0.csv", "--params", "k1", "--start", "k1=30", "-o", png])
    assert r.exit_code == 0, r.output
    (k1,) = _floats(r"│ k1\s+│ ([\d.e+-]+)", r.stdout)
    assert k1 == pytest.approx(muscle_parameters("sine").k1, rel=1e-3)  # 10 /s, Table M1
    (residual,) = _floats(r"residual norm ([\d.e+-]+) mN/mm²", r.stdout)
    assert residual < 0.05
    assert png.exists()


@pytest.mark.parametrize(
    "args,words",
    [
        (["isometric", "--parameter-set", "bogus"], ["bogus"]),
        (["fit", "{tmp}/none.csv"], ["trace file", "none.csv", "does not exist"]),
        (["fit", "{tmp}/bad.csv"], ["bad.csv"]),
        (["fit", "{tmp}/t_0.csv", "--start", "k1"], ["--start 'k1': expected name=value"]),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, monkeypatch, args, words):
    (tmp_path / "bad.csv").write_text("not,a,trace\n1,2\n")
    (tmp_path / "t_0.csv").write_text(
        "time_s,length_mm,stimulus,force_mN_per_mm2\n0,2.7,0,0\n0.001,2.7,1,0\n0.002,2.7,0,0\n"
    )
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    r = _invoke([a.replace("{tmp}", str(tmp_path)) for a in args])
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for w in words:
        assert w in lines[0], lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
