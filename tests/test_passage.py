"""The vectorised passage-time primitives equal their straightforward per-column loops bit for bit,
and the shared :class:`RunWaves` gives every analysis exactly what a fresh one gives."""

import numpy as np
import pytest

from anguilliform import load_config, simulate
from anguilliform.analysis.metrics import RunAnalysis, compute_metrics
from anguilliform.analysis.passage import (
    RunWaves,
    correlation,
    extremum_times,
    line_slope,
    unwrap_times,
)
from anguilliform.analysis.waves import VARIANTS, variant_ratio


def extremum_times_loop(t, f, t0, t1, *, maximum):
    """extremum_times as a plain per-column loop, the reference for the vectorised one (the
    parabola through the sample extremum and its neighbours, where it has a maximum)."""
    sign = 1.0 if maximum else -1.0
    idx = np.flatnonzero((t >= t0 - 1e-9) & (t < t1 - 1e-9))
    out = np.empty(f.shape[1])
    for j in range(f.shape[1]):
        i = idx[int(np.argmax(sign * f[idx, j]))]
        ti = t[i]
        if 0 < i < len(t) - 1:
            fm, f0, fp = sign * f[i - 1, j], sign * f[i, j], sign * f[i + 1, j]
            den = fm - 2 * f0 + fp
            dt = 0.5 * (t[i + 1] - t[i - 1])
            if den < 0:
                ti = ti + 0.5 * dt * (fm - fp) / den
        out[j] = ti
    return out


def unwrap_times_loop(times, period):
    """unwrap_times as a plain numpy-scalar loop, the reference for the Python-float one."""
    out = times.astype(float).copy()
    for j in range(1, len(out)):
        out[j] -= period * np.round((out[j] - out[j - 1]) / period)
    return out


@pytest.mark.parametrize("seed", range(5))
def test_extremum_times_equals_the_loop(seed):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 3.0, 400))
    phase = rng.uniform(0, 2 * np.pi, 17)
    f = np.sin(2 * np.pi * t[:, None] - phase) + 0.05 * rng.standard_normal((400, 17))
    f[:, 3] = 1.0  # flat: the first sample is the maximum, no parabola (den = 0)
    f[:, 5] = np.where(t < 1.0, 2.0, 0.0)  # the extremum at the window's first sample
    for t0, t1 in ((1.0, 2.0), (0.0, 1.3), (2.2, 3.0)):  # the first window starts at a sample
        for maximum in (True, False):
            got = extremum_times(t, f, t0, t1, maximum=maximum)
            want = extremum_times_loop(t, f, t0, t1, maximum=maximum)
            assert np.array_equal(got, want)
    # the extremum at the first and last samples of the whole record (no neighbour)
    g = np.linspace(0.0, 1.0, 50)[:, None] * np.array([1.0, -1.0])
    tg = np.linspace(0.0, 1.0, 50)
    for maximum in (True, False):
        got = extremum_times(tg, g, 0.0, 2.0, maximum=maximum)
        assert np.array_equal(got, extremum_times_loop(tg, g, 0.0, 2.0, maximum=maximum))
        assert set(got) == {0.0, 1.0}


@pytest.mark.parametrize("seed", range(5))
def test_unwrap_times_equals_the_loop(seed):
    rng = np.random.default_rng(seed)
    period = rng.uniform(0.3, 2.0)
    times = np.cumsum(rng.uniform(-0.4, 0.4, 40) * period) + rng.integers(-3, 4, 40) * period
    times[7] = times[6] + 0.5 * period  # a tie: rounded half to even, as numpy does
    assert np.array_equal(unwrap_times(times, period), unwrap_times_loop(times, period))
    odd = times.copy()
    odd[[10, 20]] = np.nan, np.inf  # non-finite entries propagate as numpy leaves them
    assert np.array_equal(unwrap_times(odd, period), unwrap_times_loop(odd, period), equal_nan=True)


@pytest.mark.parametrize("seed", range(5))
def test_line_fits_equal_numpy_bit_for_bit(seed):
    """line_slope and correlation are np.polyfit(x, y, 1)[0] and np.corrcoef(x, y)[0, 1] to the
    bit: scales from 1e-3 to 1e3, sorted and unsorted, ties and a constant x (rank 1: the same
    RankWarning)."""
    rng = np.random.default_rng(seed)
    for k in range(200):
        n = int(rng.integers(3, 70))
        scale = 10 ** rng.uniform(-3, 3)
        x = rng.normal(size=n) * scale
        if k % 5 == 0:
            x = np.round(x / scale, 1) * scale  # ties
        y = rng.normal(size=n) * 10 ** rng.uniform(-3, 3) + rng.uniform(-5, 5) * x
        if k % 3 == 0:
            y = np.sort(y)
        assert line_slope(x, y) == np.polyfit(x, y, 1)[0]
        assert correlation(x, y) == np.corrcoef(x, y)[0, 1]
        assert correlation(y, x) == np.corrcoef(y, x)[0, 1]
    flat = np.ones(6)
    with pytest.warns(np.exceptions.RankWarning):
        want = np.polyfit(flat, np.arange(6.0), 1)[0]
    with pytest.warns(np.exceptions.RankWarning):
        got = line_slope(flat, np.arange(6.0))
    assert got == want


@pytest.mark.parametrize("preset", ["control", "cpg_feedback"])
def test_shared_run_waves_equal_fresh_analyses(preset):
    """Every variant through one shared RunWaves (as compute_metrics does) equals the variant
    computed alone, and the metrics equal those from a fresh RunAnalysis."""
    cfg = load_config(preset, {"simulation.t_end": 3.0, "simulation.stop": "t_end"})
    res = simulate(cfg)
    ds = res.dataset
    shared = RunWaves(ds, cfg)
    for name, v in VARIANTS.items():
        alone = variant_ratio(ds, cfg, v)
        assert variant_ratio(ds, cfg, v, data=shared) == alone, name
    assert compute_metrics(ds, cfg, analysis=RunAnalysis(ds, cfg)) == res.metrics()
