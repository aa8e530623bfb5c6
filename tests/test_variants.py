"""Analysis uncertainty: every variant of the wave analysis recovers a known wave speed."""

import json

import numpy as np
import pytest
import xarray as xr

from anguilliform import load_config, simulate
from anguilliform.analysis.metrics import compute_metrics
from anguilliform.analysis.waves import VARIANTS, variant_ratio, wave_analysis


def travelling_wave(speed_bl: float, n_links: int = 21, cycles: float = 3.0) -> tuple:
    """A dataset of a body whose link angles carry a sinusoidal wave of known speed (BL/s)."""
    cfg = load_config(
        "prescribed",
        {"simulation.n_links": n_links, "drive.frequency": 1.0, "drive.wavelength": 1.0},
    )
    length = cfg.body.length
    h = length / n_links
    s_link = (np.arange(n_links) + 0.5) * h
    s_joint = np.arange(1, n_links) * h
    t = np.arange(0.0, cycles + 1e-9, 0.002)
    k = 2 * np.pi / (speed_bl * length)  # wavelength = speed / f, f = 1 Hz
    phase = k * s_link[None, :] - 2 * np.pi * t[:, None]
    phi = 0.3 * np.sin(phase)
    kappa = 0.3 * k * np.cos(k * s_joint[None, :] - 2 * np.pi * t[:, None])
    ds = xr.Dataset(
        {
            "phi": (("time", "link"), phi),
            "curvature": (("time", "joint"), kappa),
            "s_joint": ("joint", s_joint),
        },
        coords={"time": t},
    )
    return ds, cfg


@pytest.mark.parametrize("speed", [0.6, 0.8, 1.1])
def test_every_variant_recovers_a_known_wave_speed(speed):
    ds, cfg = travelling_wave(speed)
    for name, v in VARIANTS.items():
        # activation speed of the prescribed drive: f * wavelength = 1 BL/s, so ratio = speed
        assert variant_ratio(ds, cfg, v) == pytest.approx(speed, rel=2e-3), name


def test_variants_differ_on_a_distorted_wave():
    """A wave whose speed changes along the body: the region and regression choices matter."""
    ds, cfg = travelling_wave(0.8)
    s = ds["s_joint"].values / cfg.body.length
    t = ds["time"].values
    delay = 0.3 * s**2  # passage time grows faster than linearly: a wave slowing down
    # curvature maximal at t = delay (mod 1 s): the passage time grows faster than linearly
    ds["curvature"] = (("time", "joint"), np.cos(2 * np.pi * (t[:, None] - delay[None])))
    r_all = variant_ratio(ds, cfg, VARIANTS["default"])
    r_front = variant_ratio(ds, cfg, VARIANTS["region_to_0.9"])
    r_back = variant_ratio(ds, cfg, VARIANTS["region_from_0.2"])
    assert r_back < r_all < r_front  # slower where the passage time is steeper


def test_default_variant_is_the_ratio_and_cli_shows_variants(tmp_path):
    from typer.testing import CliRunner

    from anguilliform.cli import app

    out = tmp_path / "c.nc"
    r = CliRunner().invoke(
        app,
        [
            "run",
            "control",
            "--t-end",
            "3",
            "--set",
            "simulation.stop=t_end",
            "--json",
            "--no-plot",
            "-o",
            str(out),
        ],
    )
    assert r.exit_code == 0, r.output
    m = json.loads(r.stdout)
    v = m["wave_speed_ratio_variants"]
    assert set(v) == set(VARIANTS)
    assert v["default"] == pytest.approx(m["wave_speed_ratio"], rel=1e-12)
    assert m["wave_speed_ratio_min"] <= m["wave_speed_ratio"] <= m["wave_speed_ratio_max"]
    assert v["harmonic"] == pytest.approx(
        m["curvature_wave_speed_harmonic"] / m["activation_wave_speed"], rel=1e-9
    )


def test_undefined_variant_is_none():
    res = simulate(load_config("control", {"simulation.t_end": 1.5, "simulation.stop": "t_end"}))
    m = compute_metrics(res.dataset, res.config)
    assert m["wave_speed_ratio_variants"]["last_two_cycles"] is None  # only 1.5 cycles
    assert m["wave_speed_ratio_variants"]["default"] == pytest.approx(
        wave_analysis(res.dataset, res.config)["wave_speed_ratio"], rel=1e-12
    )
