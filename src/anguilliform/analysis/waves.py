"""Curvature and activation waves of a run (spec §9): wave speeds, phase lags and the defensible
variants of the source's analysis.

Speeds are in m/s inside and BL/s in the returned metrics; times in s; phase lags in cycles. The
passage-time primitives (passage times, local wave speed along the body) live in :mod:`.passage`;
the analyses of one run share one :class:`~.passage.RunWaves`, so each passage time is computed once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import xarray as xr

from ..config import Config
from .passage import RunWaves, fit_r2, line_slope, unwrap_times, wave_speed

__all__ = [
    "MIN_WAVE_R2",
    "VARIANTS",
    "AnalysisVariant",
    "variant_ratio",
    "wave_analysis",
    "wave_speed_ratio_variants",
]

#: Passage times fit a travelling wave when the straight line in position explains at least this
#: share of their variance (R², :func:`~.passage.fit_r2`); below it no wave speed is reported.
#: Every shipped preset's curvature fit has R² ≥ 0.92 (no_fluid; the fluid presets ≥ 0.98); the
#: CPG at feedback_gain = 1e6, which has no travelling wave, 0.002–0.49 (docs/metrics.md).
MIN_WAVE_R2 = 0.8


def wave_analysis(
    ds: xr.Dataset, config: Config, *, data: RunWaves | None = None
) -> dict[str, Any]:
    """Curvature and activation waves of the last cycle (spec §9).

    Returns the concave (minimum κ) and convex (maximum κ) passage times per joint of the region,
    their speeds, the activation onsets and speed, and the phase lag (activation onset → maximal
    convex curvature, fraction of the cycle) per joint of the region. ``data``: the run's
    :class:`~.passage.RunWaves` when the caller has one (made from ``ds`` otherwise).
    """
    data = RunWaves(ds, config) if data is None else data
    length = config.body.length
    period = data.period
    t = data.t
    t0, t1 = data.last_cycle()
    region = data.activated()  # s >= head_fraction l
    if region.size < 3:
        raise ValueError(
            f"only {region.size} joints in the analysis region s >= head_fraction l: no waves"
        )
    s = data.s_joint[region]
    in_cycle = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    kappa = data.values("curvature")[:, region]
    if np.min(np.ptp(kappa[in_cycle], axis=0)) < 1e-9:
        raise ValueError("the curvature does not oscillate at every joint of the region: no waves")
    convex, concave, harmonic = (
        data.passage_times(("joints",), k, t0, t1)[region]
        for k in ("convex", "concave", "harmonic")
    )
    # the harmonic (beyond the source): the time of maximum of each joint's first Fourier
    # harmonic, insensitive to flat-topped or double-peaked curvature maxima (which make the
    # sample maximum jump)
    r2 = {
        k: fit_r2(s, v, period)
        for k, v in (("convex", convex), ("concave", concave), ("harmonic", harmonic))
    }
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
        "curvature_wave_r2_convex": r2["convex"],
        "curvature_wave_r2_concave": r2["concave"],
        "curvature_wave_r2_harmonic": r2["harmonic"],
    }
    if config.muscle_driven and "activation" in ds:
        onsets = data.onsets(t0)  # of the left muscles (RunWaves.onsets: CPG or model)
        c_act = wave_speed(s, onsets, period)
        out["activation_wave_r2"] = fit_r2(s, onsets, period)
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
        out["activation_wave_r2"] = 1.0  # prescribed: a travelling wave by construction
    out["wave_speed_ratio"] = out["curvature_wave_speed"] / out["activation_wave_speed"]
    return out


# ---- analysis uncertainty: defensible variants of the source's wave analysis ---------------------


@dataclass(frozen=True)
class AnalysisVariant:
    """One reading of the source's wave-speed analysis (spec §9).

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
    return float(1.0 / line_slope(s, tt))


def _check_fit(s: np.ndarray, times: np.ndarray, period: float, what: str) -> None:
    """Raise ValueError when the passage times do not fit a travelling wave (R² < MIN_WAVE_R2)."""
    r2 = fit_r2(s, times, period)
    if r2 < MIN_WAVE_R2:
        raise ValueError(
            f"the {what} passage times do not fit a travelling wave (R² = {r2:.3g} < {MIN_WAVE_R2:g})"
        )


def _in_region(s: np.ndarray, start: float, end: float, length: float) -> np.ndarray:
    """Indices of the positions s (m) in [start, end] l (with a relative margin of 1e-12)."""
    return np.flatnonzero((s >= start * length * (1 - 1e-12)) & (s <= end * length * (1 + 1e-12)))


def _curvature_speed(
    data: RunWaves, points: tuple, sel: np.ndarray, t0: float, t1: float, v: AnalysisVariant
) -> float:
    """Curvature-wave speed (m/s) over [t0, t1) at the positions ``sel`` of ``data.field(points)``."""
    s = data.field(points)[0][sel]

    def speed(timing: str) -> float:
        def compute() -> float:
            times = data.passage_times(points, timing, t0, t1)[sel]
            _check_fit(s, times, data.period, f"{timing} curvature")
            return _regressed_speed(s, times, data.period, v.regression)

        return data.memo(
            ("curvature_speed", points, v.start, v.end, timing, t0, t1, v.regression), compute
        )

    if v.timing == "harmonic":
        return speed("harmonic")
    c_convex = speed("convex")
    if v.timing == "convex":
        return c_convex
    c_concave = speed("concave")
    return c_concave if v.timing == "concave" else 0.5 * (c_convex + c_concave)


def _activation_speed(data: RunWaves, joints: np.ndarray, t0: float, v: AnalysisVariant) -> float:
    """Activation-wave speed (m/s) over the joints ``joints`` (indices) from the cycle at t0."""
    config = data.config
    if not (config.muscle_driven and "activation" in data.dataset):
        d = config.drive
        return d.frequency * d.wavelength * config.body.length
    pos = np.searchsorted(data.activated(), joints)  # joints with muscles: all have onsets
    key = ("activation_speed", joints.tobytes(), t0, v.regression)

    def compute() -> float:
        s, onsets = data.s_joint[joints], data.onsets(t0)[pos]
        _check_fit(s, onsets, data.period, "activation")
        return _regressed_speed(s, onsets, data.period, v.regression)

    return data.memo(key, compute)


def variant_ratio(
    ds: xr.Dataset, config: Config, v: AnalysisVariant, *, data: RunWaves | None = None
) -> float:
    """Curvature/activation wave-speed ratio of a run under one analysis variant.

    ``data`` as in :func:`wave_analysis`. Raises ValueError when the variant is undefined for the
    run (too short, too few points).
    """
    data = RunWaves(ds, config) if data is None else data
    length, period = config.body.length, data.period
    _, t1 = data.last_cycle()
    if t1 - v.cycles * period < float(data.t[0]) - 1e-9:
        raise ValueError(f"the run covers less than {v.cycles} cycles")
    head = config.activation.head_fraction  # the region of wave_analysis starts here
    start = head if v.start is None else v.start
    # joints whose onsets give the activation wave (only joints with muscles have onsets)
    lo = max(start, head) if config.muscle_driven else start
    joints = _in_region(data.s_joint, lo, v.end, length)
    if joints.size < 3:
        raise ValueError(f"only {joints.size} joints in the region")
    if v.points == "joints":
        points: tuple = ("joints",)
        sel = _in_region(data.s_joint, start, v.end, length)
    else:
        points = ("spline", start, v.end, v.n_points)
        sel = np.arange(v.n_points)
    c_curv, c_act = [], []
    for k in range(v.cycles):
        a, b = t1 - (k + 1) * period, t1 - k * period
        c_curv.append(_curvature_speed(data, points, sel, a, b, v))
        c_act.append(_activation_speed(data, joints, a, v))
    return float(np.mean(c_curv) / np.mean(c_act))


def wave_speed_ratio_variants(
    ds: xr.Dataset,
    config: Config,
    *,
    data: RunWaves | None = None,
    reasons: dict[str, str] | None = None,
) -> dict[str, float | None]:
    """The wave-speed ratio under every variant of :data:`VARIANTS` (None where undefined, e.g.
    too short a run or passage times that do not fit a travelling wave); ``data`` as in
    :func:`wave_analysis` (one for all variants: they share passage times). ``reasons``, if given,
    receives {variant: why it is undefined}."""
    data = RunWaves(ds, config) if data is None else data
    out: dict[str, float | None] = {}
    for name, v in VARIANTS.items():
        try:
            out[name] = variant_ratio(ds, config, v, data=data)
        except (ValueError, np.linalg.LinAlgError) as exc:
            out[name] = None
            if reasons is not None:
                reasons[name] = str(exc)
    return out
