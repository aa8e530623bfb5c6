"""Curvature and activation waves of a run (spec §9): passage times, wave speeds, phase lags,
local wave speed along the body, and the defensible variants of the source's analysis (issue 13).

Speeds are in m/s inside and BL/s in the returned metrics; times in s; phase lags in cycles.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline

from ..config import Config
from ..model.activation import Activation
from .swimming import last_cycle

__all__ = [
    "VARIANTS",
    "AnalysisVariant",
    "extremum_times",
    "local_wave_speed",
    "measured_onsets",
    "unwrap_times",
    "variant_ratio",
    "wave_analysis",
    "wave_speed",
    "wave_speed_ratio_variants",
]


def extremum_times(
    t: np.ndarray, f: np.ndarray, t0: float, t1: float, *, maximum: bool
) -> np.ndarray:
    """Time of the maximum (or minimum) of each column of f (n_t, n) within [t0, t1) (s).

    The sample extremum is refined by a parabola through it and its two neighbours.
    """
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


def unwrap_times(times: np.ndarray, period: float) -> np.ndarray:
    """Shift times by whole periods so that successive differences lie in (−T/2, T/2]."""
    out = times.astype(float).copy()
    for j in range(1, len(out)):
        d = out[j] - out[j - 1]
        out[j] -= period * np.round(d / period)
    return out


def wave_speed(s: np.ndarray, times: np.ndarray, period: float) -> float:
    """Speed (m/s) of a wave whose passage times at positions s are ``times``: slope of s vs t."""
    tt = unwrap_times(times, period)
    if np.ptp(tt) <= 1e-12 * period:  # e.g. a body settling into a static shape
        raise ValueError("every position passes at the same time: no travelling wave")
    return float(np.polyfit(tt, s, 1)[0])


def wave_analysis(ds: xr.Dataset, config: Config) -> dict[str, Any]:
    """Curvature and activation waves of the last cycle (spec §9).

    Returns the concave (minimum κ) and convex (maximum κ) passage times per joint of the region,
    their speeds, the activation onsets and speed, and the phase lag (activation onset → maximal
    convex curvature, fraction of the cycle) per joint of the region.
    """
    length = config.body.length
    period = 1.0 / config.frequency
    t = ds["time"].values
    t0, t1 = last_cycle(ds, config)
    s_joint = ds["s_joint"].values
    region = np.flatnonzero(s_joint >= config.activation.head_fraction * length * (1 - 1e-12))
    if region.size < 3:
        raise ValueError(
            f"only {region.size} joints in the analysis region s >= head_fraction l: no waves"
        )
    kappa = ds["curvature"].values[:, region]
    s = s_joint[region]
    in_cycle = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    if np.min(np.ptp(kappa[in_cycle], axis=0)) < 1e-9:
        raise ValueError("the curvature does not oscillate at every joint of the region: no waves")
    convex = extremum_times(t, kappa, t0, t1, maximum=True)
    concave = extremum_times(t, kappa, t0, t1, maximum=False)
    # beyond the source: the time of maximum of each joint's first Fourier harmonic, insensitive
    # to flat-topped or double-peaked curvature maxima (which make the sample maximum jump)
    harmonic = _harmonic_times(t, kappa, t0, t1, period)
    c_harm = wave_speed(s, harmonic, period)
    c_convex = wave_speed(s, convex, period)
    c_concave = wave_speed(s, concave, period)
    out: dict[str, Any] = {
        "region": region,
        "s": s,
        "t_convex": convex,
        "t_concave": concave,
        "curvature_wave_speed_convex": c_convex / length,
        "curvature_wave_speed_concave": c_concave / length,
        "curvature_wave_speed": 0.5 * (c_convex + c_concave) / length,
        "t_harmonic": harmonic,
        "curvature_wave_speed_harmonic": c_harm / length,
    }
    if config.muscle_driven and "activation" in ds:
        # onsets of the left muscles from the activation model itself (exact switching times; the
        # sampled field knows them only to one output interval, see measured_onsets)
        if "cpg_phase" in ds:  # onsets where the oscillator phase crosses a multiple of 2 pi
            onsets = _phase_crossings(t, ds["cpg_phase"].values[:, region], t0)
        else:
            onsets = Activation.from_config(config, s_joint).onset_times(t0)
        c_act = wave_speed(s, onsets, period)
        # continuous along the body (successive joints differ by less than half a cycle), with
        # the head-most joint in [-1/2, 1/2): negative when the curvature peak precedes the onset
        lag = unwrap_times(convex - onsets, period) / period
        lag -= np.floor(lag[0] + 0.5)
        lag_h = unwrap_times(harmonic - onsets, period) / period
        lag_h -= np.floor(lag_h[0] + 0.5)
        out.update(
            t_onset=onsets,
            activation_wave_speed=c_act / length,
            phase_lag=lag,
            phase_lag_harmonic=lag_h,
        )
    else:
        d = config.drive
        out["activation_wave_speed"] = d.frequency * d.wavelength  # the prescribed wave's speed
    out["wave_speed_ratio"] = out["curvature_wave_speed"] / out["activation_wave_speed"]
    return out


def _phase_crossings(t: np.ndarray, theta: np.ndarray, t0: float) -> np.ndarray:
    """First time >= t0 at which each column of theta (rad, increasing) crosses 2 pi n (s)."""
    out = np.empty(theta.shape[1])
    for j in range(theta.shape[1]):
        c = theta[:, j] / (2 * np.pi)
        k = np.ceil(np.interp(t0, t, c) - 1e-12)
        i = int(np.searchsorted(c, k)) if np.all(np.diff(c) > 0) else int(np.argmax(c >= k))
        i = min(max(i, 1), len(t) - 1)
        out[j] = t[i - 1] + (k - c[i - 1]) * (t[i] - t[i - 1]) / (c[i] - c[i - 1])
    return out


def measured_onsets(t: np.ndarray, act: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """Onset times (s) of each column of the sampled stimulus in [t0, t1): midpoint of the 0 → 1 step."""
    out = np.empty(act.shape[1])
    for j in range(act.shape[1]):
        rises = np.flatnonzero((act[1:, j] > 0.5) & (act[:-1, j] < 0.5)) + 1
        rises = rises[(t[rises] >= t0 - 1e-9) & (t[rises] < t1 + 1e-9)]
        if rises.size == 0:
            raise ValueError(
                f"joint {j}: no activation onset in the last cycle [{t0:.4g}, {t1:.4g}] s"
            )
        i = rises[0]
        out[j] = 0.5 * (t[i - 1] + t[i])
    return out


# ---- analysis uncertainty: defensible variants of the source's wave analysis ---------------------


@dataclass(frozen=True)
class AnalysisVariant:
    """One reading of the source's wave-speed analysis (spec §9; issue 13).

    The source says: interpolate φ by a cubic spline in s, differentiate, take the times of maximal
    concave and convex curvature in a cycle at each position and regress position against time over
    the active region. It leaves open where the curvature is sampled, the exact region, how many
    cycles, how a maximum is timed and which way the regression goes. Each field is one of those
    choices; the defaults are those of :func:`wave_analysis` (``wave_speed_ratio``).
    """

    label: str
    points: Literal["joints", "spline"] = "joints"  # spline κ at the joints, or at n_points
    n_points: int = 60  # spline points on [start, end] l when points = "spline"
    start: float | None = None  # region start (fraction of l); None: head_fraction (muscles)
    end: float = 1.0  # region end (fraction of l)
    cycles: int = 1  # the last cycle, or the mean over the last two
    timing: Literal["peak", "convex", "concave", "harmonic"] = "peak"
    regression: Literal["s_on_t", "t_on_s"] = "s_on_t"


#: The variants reported as ``wave_speed_ratio_variants``; ``default`` is ``wave_speed_ratio``.
VARIANTS: dict[str, AnalysisVariant] = {
    "default": AnalysisVariant(
        "spline κ at the joints, s ≥ 0.1 l, last cycle, mean of concave and convex peak times, "
        "position regressed on time"
    ),
    "time_on_position": AnalysisVariant(
        "time regressed on position (speed = 1 / slope)", regression="t_on_s"
    ),
    "convex_only": AnalysisVariant("maximal convex curvature only", timing="convex"),
    "concave_only": AnalysisVariant("maximal concave curvature only", timing="concave"),
    "harmonic": AnalysisVariant(
        "time of maximum of each position's first Fourier harmonic", timing="harmonic"
    ),
    "last_two_cycles": AnalysisVariant("mean speed of the last two cycles", cycles=2),
    "spline_points": AnalysisVariant(
        "spline κ at 60 points on 0.1–0.95 l", points="spline", start=0.1, end=0.95
    ),
    "region_from_0.2": AnalysisVariant("region s ≥ 0.2 l", start=0.2),
    "region_to_0.9": AnalysisVariant("region s ≤ 0.9 l (tail tip left out)", end=0.9),
    "spline_two_cycles_t_on_s": AnalysisVariant(
        "spline κ at 60 points on 0.1–0.95 l, last two cycles, time regressed on position",
        points="spline",
        start=0.1,
        end=0.95,
        cycles=2,
        regression="t_on_s",
    ),
}


def _regressed_speed(s: np.ndarray, times: np.ndarray, period: float, regression: str) -> float:
    if regression == "s_on_t":
        return wave_speed(s, times, period)
    tt = unwrap_times(times, period)
    return float(1.0 / np.polyfit(s, tt, 1)[0])


def _harmonic_times(
    t: np.ndarray, f: np.ndarray, t0: float, t1: float, period: float
) -> np.ndarray:
    """Time (s) in [t0, t0 + T) of the maximum of each column's first Fourier harmonic over [t0, t1)."""
    w = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    coef = (f[w] * np.exp(2j * np.pi * t[w, None] / period)).sum(axis=0)
    return np.mod(np.angle(coef), 2 * np.pi) / (2 * np.pi) * period + t0


def _curvature_speed(
    t: np.ndarray, s: np.ndarray, kappa: np.ndarray, t0: float, t1: float, v: AnalysisVariant,
    period: float,
) -> float:  # fmt: skip
    """Curvature-wave speed (m/s) over [t0, t1) of the field kappa (n_t, n_s) at positions s."""

    def speed(times: np.ndarray) -> float:
        return _regressed_speed(s, times, period, v.regression)

    if v.timing == "harmonic":
        return speed(_harmonic_times(t, kappa, t0, t1, period))
    c_convex = speed(extremum_times(t, kappa, t0, t1, maximum=True))
    if v.timing == "convex":
        return c_convex
    c_concave = speed(extremum_times(t, kappa, t0, t1, maximum=False))
    return c_concave if v.timing == "concave" else 0.5 * (c_convex + c_concave)


def _activation_speed(
    ds: xr.Dataset, config: Config, joints: np.ndarray, t0: float, v: AnalysisVariant
) -> float:
    """Activation-wave speed (m/s) over the joints ``joints`` (indices) from the cycle at t0."""
    period = 1.0 / config.frequency
    if not (config.muscle_driven and "activation" in ds):
        d = config.drive
        return d.frequency * d.wavelength * config.body.length
    s_joint = ds["s_joint"].values
    if "cpg_phase" in ds:
        onsets = _phase_crossings(ds["time"].values, ds["cpg_phase"].values[:, joints], t0)
    else:
        act = Activation.from_config(config, s_joint)
        pos = np.searchsorted(act.joints, joints)
        onsets = act.onset_times(t0)[pos]
    return _regressed_speed(s_joint[joints], onsets, period, v.regression)


def variant_ratio(ds: xr.Dataset, config: Config, v: AnalysisVariant) -> float:
    """Curvature/activation wave-speed ratio of a run under one analysis variant.

    Raises ValueError when the variant is undefined for the run (too short, too few points).
    """
    length = config.body.length
    period = 1.0 / config.frequency
    t = ds["time"].values
    _, t1 = last_cycle(ds, config)
    if t1 - v.cycles * period < float(t[0]) - 1e-9:
        raise ValueError(f"the run covers less than {v.cycles} cycles")
    s_joint = ds["s_joint"].values
    head = config.activation.head_fraction  # the region of wave_analysis starts here
    start = head if v.start is None else v.start
    # joints whose onsets give the activation wave (only joints with muscles have onsets)
    lo = max(start, head) if config.muscle_driven else start
    joints = np.flatnonzero(
        (s_joint >= lo * length * (1 - 1e-12)) & (s_joint <= v.end * length * (1 + 1e-12))
    )
    if joints.size < 3:
        raise ValueError(f"only {joints.size} joints in the region")
    if v.points == "joints":
        sel = np.flatnonzero(
            (s_joint >= start * length * (1 - 1e-12)) & (s_joint <= v.end * length * (1 + 1e-12))
        )
        s, kappa = s_joint[sel], ds["curvature"].values[:, sel]
    else:
        s = np.linspace(start, v.end, v.n_points) * length
        h = length / ds.sizes["link"]
        s_link = (np.arange(ds.sizes["link"]) + 0.5) * h
        kappa = CubicSpline(s_link, ds["phi"].values, axis=1)(s, 1)
    c_curv, c_act = [], []
    for k in range(v.cycles):
        a, b = t1 - (k + 1) * period, t1 - k * period
        c_curv.append(_curvature_speed(t, s, kappa, a, b, v, period))
        c_act.append(_activation_speed(ds, config, joints, a, v))
    return float(np.mean(c_curv) / np.mean(c_act))


def wave_speed_ratio_variants(ds: xr.Dataset, config: Config) -> dict[str, float | None]:
    """The wave-speed ratio under every variant of :data:`VARIANTS` (None where undefined)."""
    out: dict[str, float | None] = {}
    for name, v in VARIANTS.items():
        try:
            out[name] = variant_ratio(ds, config, v)
        except (ValueError, np.linalg.LinAlgError):
            out[name] = None
    return out


def local_wave_speed(
    s: np.ndarray, times: np.ndarray, period: float, degree: int = 3, n: int = 101
) -> tuple[np.ndarray, np.ndarray]:
    """Local wave speed (m/s) along the body from the passage times ``times`` at positions ``s``.

    The passage time is smoothed by a polynomial of ``degree`` in s (least squares; single-joint
    noise in the timing of a flat-topped maximum would dominate finite differences), and the
    local speed is 1 / (dt/ds) on ``n`` points spanning s. Returns (positions, speeds).
    """
    if len(s) <= degree + 1:
        raise ValueError(f"{len(s)} positions: too few for a degree-{degree} fit")
    tt = unwrap_times(times, period)
    scale = float(s[-1] - s[0])
    p = np.polyfit((s - s[0]) / scale, tt, degree)
    grid = np.linspace(s[0], s[-1], n)
    slowness = np.polyval(np.polyder(p), (grid - s[0]) / scale) / scale  # s/m
    with np.errstate(divide="ignore"):
        return grid, 1.0 / slowness
