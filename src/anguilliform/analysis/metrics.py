"""Derived quantities of a run (spec §9): swimming, amplitudes, waves, phase lags, muscle work.

Every function reads only the saved dataset (and its configuration), so metrics recomputed from a
result file equal those of the run. Lengths are reported in body lengths (BL), speeds in BL/s,
work in J over the last cycle (units: :data:`METRIC_UNITS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline

from ..config import Config
from ..model.activation import Activation

#: Unit of every metric of :func:`compute_metrics` (docs/metrics.md); BL = body length. Shown by
#: the metrics table and ``run --json`` (``"units"``); "1": dimensionless.
METRIC_UNITS: dict[str, str] = {
    "swim_speed": "BL/s",
    "turning_radius": "BL",
    "head_amplitude": "BL",
    "tail_amplitude": "BL",
    "heading_drift": "rad/cycle",
    "heading": "rad",
    "cycle_start_s": "s",
    "cycle_end_s": "s",
    "curvature_wave_speed": "BL/s",
    "curvature_wave_speed_convex": "BL/s",
    "curvature_wave_speed_concave": "BL/s",
    "curvature_wave_speed_harmonic": "BL/s",
    "activation_wave_speed": "BL/s",
    "wave_speed_ratio": "1",
    "slip": "1",
    "phase_lag_24": "cycle",
    "phase_lag_76": "cycle",
    "phase_lag_harmonic_24": "cycle",
    "phase_lag_harmonic_76": "cycle",
    "cpg_frequency": "Hz",
    "work_net": "J/cycle",
    "work_positive": "J/cycle",
    "work_negative": "J/cycle",
    "simulated_time_s": "s",
    "wall_time_s": "s",
    "n_links": "1",
    "steady_reached": "boolean",
    "heading_drift_spread": "1",
    "curvature_wave_local_min_position": "BL",
    "curvature_wave_tail_slowness": "1",
    "phase_lag_rostral": "cycle",
    "phase_lag_front_mean": "cycle",
    "wave_speed_ratio_variants": "1",
    "wave_speed_ratio_min": "1",
    "wave_speed_ratio_max": "1",
}
__all__ = [
    "METRIC_UNITS",
    "VARIANTS",
    "AnalysisVariant",
    "compute_metrics",
    "extremum_times",
    "local_wave_speed",
    "variant_ratio",
    "wave_analysis",
    "wave_speed",
    "wave_speed_ratio_variants",
]


def last_cycle(ds: xr.Dataset, config: Config) -> tuple[float, float]:
    """(t_start, t_end) of the last full cycle recorded (s)."""
    period = 1.0 / config.frequency
    t = ds["time"].values
    t1 = float(t[-1])
    t0 = t1 - period
    if t0 < float(t[0]) - 1e-9:
        raise ValueError(
            f"the run covers {t1 - t[0]:.4g} s, less than one cycle ({period:.4g} s): no cycle metrics"
        )
    return max(t0, float(t[0])), t1


def _window(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    return (t >= t0 - 1e-9) & (t <= t1 + 1e-9)


def _end_points(ds: xr.Dataset, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Head and tail end points (n_t, 2) in m: r_1 − (h/2) t_1 and r_N + (h/2) t_N."""
    phi = ds["phi"].values
    x, y = ds["x"].values, ds["y"].values
    head = np.stack(
        [x[:, 0] - 0.5 * h * np.cos(phi[:, 0]), y[:, 0] - 0.5 * h * np.sin(phi[:, 0])], -1
    )
    tail = np.stack(
        [x[:, -1] + 0.5 * h * np.cos(phi[:, -1]), y[:, -1] + 0.5 * h * np.sin(phi[:, -1])], -1
    )
    return head, tail


def swimming_metrics(ds: xr.Dataset, config: Config) -> dict[str, Any]:
    """Speed, amplitudes and heading of the last full cycle (spec §9)."""
    length = config.body.length
    period = 1.0 / config.frequency
    t = ds["time"].values
    t0, t1 = last_cycle(ds, config)
    com = np.stack([ds["com_x"].values, ds["com_y"].values], -1)
    c0 = np.array([np.interp(t0, t, com[:, 0]), np.interp(t0, t, com[:, 1])])
    disp = com[-1] - c0
    dist = float(np.hypot(*disp))
    e = disp / dist if dist > 0 else np.array([-1.0, 0.0])
    normal = np.array([-e[1], e[0]])
    w = _window(t, t0, t1)
    h = length / config.simulation.n_links
    head, tail = _end_points(ds, h)
    amp = [float(np.ptp((p[w] - c0) @ normal)) / 2 / length for p in (head, tail)]
    drift = None
    if t0 - period >= t[0] - 1e-9:
        cm1 = np.array([np.interp(t0 - period, t, com[:, k]) for k in range(2)])
        d_prev = c0 - cm1
        drift = float(math.atan2(d_prev[0] * disp[1] - d_prev[1] * disp[0], d_prev @ disp))
    radius = None
    if drift is not None and abs(drift) > 1e-12:
        radius = dist / abs(drift) / length  # arc per cycle / angle per cycle
    # steadiness of a turn: heading drift of each of the last three cycles (needs four cycles)
    drifts = []
    if t1 - 4 * period >= t[0] - 1e-9:
        ends = [np.array([np.interp(t1 - k * period, t, com[:, i]) for i in range(2)])
                for k in range(5) if t1 - k * period >= t[0] - 1e-9]  # fmt: skip
        steps = [ends[k] - ends[k + 1] for k in range(len(ends) - 1)]
        for a, b in zip(steps[1:], steps[:-1], strict=True):  # (earlier, later) cycle pairs
            drifts.append(float(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b)))
    spread = None
    if len(drifts) >= 3 and abs(np.mean(drifts)) > 1e-12:
        spread = float(np.ptp(drifts) / abs(np.mean(drifts)))
    return {
        "swim_speed": dist / period / length,
        "turning_radius": radius,
        "head_amplitude": amp[0],
        "tail_amplitude": amp[1],
        "heading_drift": drift,
        "heading_drift_spread": spread,
        "heading": float(math.atan2(e[1], e[0])),
        "cycle_start_s": t0,
        "cycle_end_s": t1,
    }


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
    w = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    coef = (kappa[w] * np.exp(2j * np.pi * t[w, None] / period)).sum(axis=0)
    harmonic = np.mod(np.angle(coef), 2 * np.pi) / (2 * np.pi) * period + t0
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


def muscle_power(ds: xr.Dataset, config: Config) -> tuple[np.ndarray, np.ndarray]:
    """Times (n_t,) of the last cycle and the power −f_X V_X (W) of every muscle, (n_t, 2, N−1).

    V_X is the lengthening rate of (S 36) at body scale (m/s), f_X the force of ``muscle_force``.
    """
    t = ds["time"].values
    t0, t1 = last_cycle(ds, config)
    w = _window(t, t0, t1)
    h = config.body.length / config.simulation.n_links
    psi = ds["joint_angle"].values[w]
    dpsi = np.diff(ds["omega"].values[w], axis=1)
    body = config.body
    bj = body.head_half_width * (1 - body.taper * ds["s_joint"].values / body.length)
    arm = bj / 2 if config.muscle.arm == "half_width" else bj
    ch, sh = np.cos(psi / 2), np.sin(psi / 2)
    vel = np.stack([(-0.5 * h * sh + arm * ch) * dpsi, (-0.5 * h * sh - arm * ch) * dpsi], 1)
    return t[w], -ds["muscle_force"].values[w] * vel


def muscle_work(ds: xr.Dataset, config: Config) -> dict[str, np.ndarray]:
    """Work (J) of each muscle over the last cycle: −∫ f_X V_X dt (spec §9), shape (2, N−1).

    Returns net, positive and negative parts (the latter ≤ 0).
    """
    tw, power = muscle_power(ds, config)
    net = np.trapezoid(power, tw, axis=0)
    pos = np.trapezoid(np.clip(power, 0, None), tw, axis=0)
    neg = np.trapezoid(np.clip(power, None, 0), tw, axis=0)
    return {"net": net, "positive": pos, "negative": neg}


def compute_metrics(ds: xr.Dataset, config: Config) -> dict[str, Any]:
    """All scalar metrics of a run; keys documented in docs/metrics (README)."""
    m: dict[str, Any] = {}
    m.update(swimming_metrics(ds, config))
    try:
        waves = wave_analysis(ds, config)
    except ValueError:  # too few joints in the region: wave metrics undefined (None)
        keys = ("curvature_wave_speed", "curvature_wave_speed_convex", "curvature_wave_speed_concave",
                "activation_wave_speed", "wave_speed_ratio", "slip", "wave_speed_ratio_min",
                "wave_speed_ratio_max")  # fmt: skip
        m.update(dict.fromkeys(keys))
        m["wave_speed_ratio_variants"] = {}
        waves = None
    if waves is not None:
        _wave_metrics(m, waves, config)
        variants = wave_speed_ratio_variants(ds, config)
        m["wave_speed_ratio_variants"] = variants
        finite = [v for v in variants.values() if v is not None]
        m["wave_speed_ratio_min"] = min(finite)
        m["wave_speed_ratio_max"] = max(finite)
    if config.muscle_driven and "muscle_force" in ds:
        work = muscle_work(ds, config)
        m["work_net"] = float(work["net"].sum())
        m["work_positive"] = float(work["positive"].sum())
        m["work_negative"] = float(work["negative"].sum())
    m["simulated_time_s"] = float(ds["time"].values[-1])
    m["wall_time_s"] = float(ds.attrs.get("wall_time_s", float("nan")))
    m["n_links"] = int(ds.sizes["link"])
    m["steady_reached"] = bool(ds.attrs.get("steady_reached", 0))
    if "cpg_phase" in ds:  # oscillator frequency over the last cycle, mean over the chain (Hz)
        t = ds["time"].values
        t0, t1 = last_cycle(ds, config)
        th = ds["cpg_phase"].values[:, ds["has_muscle"].values > 0]
        d = np.array([np.interp(t1, t, c) - np.interp(t0, t, c) for c in th.T])
        m["cpg_frequency"] = float(np.mean(d) / (2 * np.pi * (t1 - t0)))
    return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in m.items()}


def _wave_metrics(m: dict[str, Any], waves: dict[str, Any], config: Config) -> None:
    m["curvature_wave_speed"] = waves["curvature_wave_speed"]
    m["curvature_wave_speed_convex"] = waves["curvature_wave_speed_convex"]
    m["curvature_wave_speed_concave"] = waves["curvature_wave_speed_concave"]
    m["activation_wave_speed"] = waves["activation_wave_speed"]
    m["wave_speed_ratio"] = waves["wave_speed_ratio"]
    m["slip"] = m["swim_speed"] / waves["curvature_wave_speed"]
    m["curvature_wave_speed_harmonic"] = waves["curvature_wave_speed_harmonic"]
    # where the curvature wave is slowest along the body, and how much faster it is at the tail
    try:
        period = 1.0 / config.frequency
        grid, c_vex = local_wave_speed(waves["s"], waves["t_convex"], period)
        _, c_cave = local_wave_speed(waves["s"], waves["t_concave"], period)
        slowness = 0.5 * (1 / c_vex + 1 / c_cave)  # mean passage time per length (s/m)
        i = int(np.argmax(slowness))
        m["curvature_wave_local_min_position"] = float(grid[i] / config.body.length)
        # 1: slowest at the tail; < 1: faster towards the tail; <= 0: the tail tip bends first
        m["curvature_wave_tail_slowness"] = float(slowness[-1] / slowness[i])
    except (ValueError, np.linalg.LinAlgError):
        m["curvature_wave_local_min_position"] = m["curvature_wave_tail_slowness"] = None
    if "phase_lag" in waves:
        s_rel = waves["s"] / config.body.length
        m["phase_lag_rostral"] = float(waves["phase_lag"][0])
        m["phase_lag_front_mean"] = float(np.mean(waves["phase_lag"][s_rel <= 0.5]))
        for frac in (0.24, 0.76):
            m[f"phase_lag_{round(frac * 100)}"] = float(np.interp(frac, s_rel, waves["phase_lag"]))
            m[f"phase_lag_harmonic_{round(frac * 100)}"] = float(
                np.interp(frac, s_rel, waves["phase_lag_harmonic"])
            )


def per_joint_arrays(ds: xr.Dataset, config: Config) -> xr.Dataset:
    """The dataset with the per-joint analysis added: ``phase_lag`` (joint), ``work_per_joint`` etc."""
    if not config.muscle_driven or "muscle_force" not in ds:
        return ds.copy()
    nj = ds.sizes["joint"]
    lag = np.full(nj, np.nan)
    new: dict = {}
    try:
        waves = wave_analysis(ds, config)
        lag[waves["region"]] = waves["phase_lag"]
        lag_h = np.full(nj, np.nan)
        lag_h[waves["region"]] = waves["phase_lag_harmonic"]
        new["phase_lag_harmonic"] = (
            "joint",
            lag_h,
            {
                "units": "1",
                "long_name": "phase lag, fraction of a cycle: onset -> max of the first harmonic of curvature",
            },
        )
    except ValueError:  # no waves to analyse (fewer than 3 active joints)
        pass
    new["phase_lag"] = ("joint", lag, {"units": "1", "note": "NaN at joints without muscles",
                                       "long_name": "phase lag, fraction of a cycle: onset -> max convex curvature"})  # fmt: skip
    work = muscle_work(ds, config)
    for k, name in (("net", "work_per_joint"), ("positive", "work_positive_per_joint"),
                    ("negative", "work_negative_per_joint")):  # fmt: skip
        new[name] = (
            ("side", "joint"),
            work[k],
            {"units": "J", "long_name": f"{k} muscle work over the last cycle"},
        )
    return ds.assign(new)  # one merge (per-run overhead in sweeps)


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
