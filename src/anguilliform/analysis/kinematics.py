"""The model's wave analysis applied to a measured midline (docs/kinematics.md).

A tracked midline comes in an unknown length unit, with the swimmer anywhere in the image, frames
at uneven times or missing, and noise on every point. The analysis therefore:

1. measures each frame's arc length from its points, resamples the frame to ``n_grid`` points
   uniform in arc length and expresses positions in body lengths (BL: the median frame length);
2. takes the tangent angle θ = atan2(Δy, Δx) of each resampled segment (at segment midpoints),
   unwrapped along the body, and the curvature κ = ∂θ/∂s (1/BL) at the interior grid points as
   the derivative of a smoothing spline of θ(s) per frame: smoothing by generalised
   cross-validation (``scipy.interpolate.make_smoothing_spline``, ``lam=None``) or, given the
   position noise σ, ``UnivariateSpline`` with residual sum n σ_θ², σ_θ = √2 σ / Δs;
3. smooths κ(t) and the lateral position of every grid point in time by a GCV smoothing spline
   through the frames present (uneven times, dropped frames) and samples them on a uniform grid
   at the median frame interval;
4. times the curvature maxima and minima in the last full cycle and regresses position on time
   (:func:`~.passage.extremum_times`, :func:`~.passage.wave_speed`, :func:`~.passage.fit_r2`),
   as :func:`~.waves.wave_analysis` does for a run, over the region s ≥ ``start`` BL;
5. measures swimming relative to the swimmer: the direction and speed of the arclength centroid
   over the cycle, and the lateral excursion (half peak-to-peak, BL) of each point across it.

Shapes: ``n_frames`` frames kept, ``n_grid`` grid points (head 0 to tail 1 BL), ``n_grid − 2``
interior points carrying κ, ``n_t`` uniform time samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline, UnivariateSpline, make_smoothing_spline
from scipy.optimize import minimize_scalar

from .midline import MidlineTable
from .passage import extremum_times, fit_r2, wave_speed
from .swimming import STILL

__all__ = [
    "KINEMATICS_UNITS",
    "CurvatureField",
    "analyse_midline",
    "curvature_field",
    "dominant_frequency",
    "raw_frequency",
]

#: Units of :func:`analyse_midline`'s scalar results ("length unit": that of the midline file).
KINEMATICS_UNITS = {
    "frequency": "Hz",
    "frequency_estimated": "boolean",
    "body_length": "length unit",
    "n_frames": "1",
    "n_grid": "1",
    "max_frame_gap": "s",
    "curvature_wave_speed": "BL/s",
    "curvature_wave_speed_convex": "BL/s",
    "curvature_wave_speed_concave": "BL/s",
    "curvature_wave_r2": "1",
    "curvature_wave_r2_convex": "1",
    "curvature_wave_r2_concave": "1",
    "wavelength": "BL",
    "swim_speed": "BL/s",
    "slip": "1",
    "head_amplitude": "BL",
    "tail_amplitude": "BL",
    "cycle_start_s": "s",
    "cycle_end_s": "s",
}


@dataclass(frozen=True)
class CurvatureField:
    """A midline resampled on a uniform arc-length grid and its curvature, frame by frame."""

    time: np.ndarray  # (n_frames,) s
    s: np.ndarray  # (n_grid,) BL from the head
    points: np.ndarray  # (n_frames, n_grid, 2) BL, the file's axes
    kappa: np.ndarray  # (n_frames, n_grid - 2) 1/BL at s[1:-1]
    body_length: float  # the file's length unit: median frame arc length


def _frame_curvature(
    u_mid: np.ndarray, theta: np.ndarray, u_at: np.ndarray, sigma_theta: float | None
) -> np.ndarray:
    """∂θ/∂u at ``u_at`` of a smoothing spline of θ(u_mid) (GCV, or residual n σ_θ²)."""
    if sigma_theta is None:
        spl = make_smoothing_spline(u_mid, theta, lam=None)
        return spl.derivative()(u_at)
    uspl = UnivariateSpline(u_mid, theta, k=3, s=u_mid.size * sigma_theta**2)
    return uspl.derivative()(u_at)


def _resample(table: MidlineTable, n_grid: int | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frame times (n_frames,) s, points on the uniform grid (n_frames, n_grid, 2) in the file's
    unit, and each frame's arc length (n_frames,) (module docstring, step 1)."""
    times, frames = table.frames(min_points=6)
    if times.size < 4:
        raise ValueError(f"{times.size} frames with at least 6 points: too few to analyse")
    n = int(np.median([f.shape[0] for f in frames])) if n_grid is None else n_grid
    if n < 6:
        raise ValueError(f"n_grid = {n}: at least 6 grid points are needed")
    u = np.linspace(0.0, 1.0, n)
    points = np.empty((times.size, n, 2))
    lengths = np.empty(times.size)
    for k, f in enumerate(frames):
        s_k = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(f, axis=0).T))])
        lengths[k] = s_k[-1]
        if lengths[k] <= 0:
            raise ValueError(f"the frame at t = {times[k]:.6g} s has no arc length")
        points[k] = np.stack([np.interp(u * s_k[-1], s_k, f[:, i]) for i in range(2)], -1)
    return times, points, lengths


def _tangent_angles(points: np.ndarray) -> np.ndarray:
    """θ (n_frames, n_grid − 1) rad of every resampled segment, unwrapped along the body."""
    d = np.diff(points, axis=1)
    return np.unwrap(np.arctan2(d[..., 1], d[..., 0]), axis=1)


def curvature_field(
    table: MidlineTable,
    *,
    n_grid: int | None = None,
    noise: float | None = None,
    t_from: float = -np.inf,
) -> CurvatureField:
    """Resample the frames of ``table`` at t ≥ ``t_from`` (s) and compute their curvature
    (module docstring, steps 1–2).

    ``n_grid``: grid points (default: the median number of points per frame). ``noise``: the
    standard deviation of each tracked coordinate, in the file's length unit (None: GCV; 0: an
    interpolating spline, for noise-free midlines such as the model's).
    """
    times, points, lengths = _resample(table, n_grid)
    body = float(np.median(lengths))
    keep = times >= t_from - 1e-9
    times, points, lengths = times[keep], points[keep], lengths[keep]
    n = points.shape[1]
    u = np.linspace(0.0, 1.0, n)
    u_mid, u_in = 0.5 * (u[1:] + u[:-1]), u[1:-1]
    theta = _tangent_angles(points)
    kappa = np.empty((times.size, n - 2))
    for k in range(times.size):
        sig = None if noise is None else math.sqrt(2.0) * noise / (lengths[k] / (n - 1))
        kappa[k] = _frame_curvature(u_mid, theta[k], u_in, sig)  # 1/BL: u is in frame lengths
    return CurvatureField(times, u, points / body, kappa, body)


def _in_time(t: np.ndarray, f: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """f (n_frames, m) at uneven frame times t, sampled at grid (n_t,) through a cubic spline in t
    (the frames present: dropped frames are bridged)."""
    return CubicSpline(t, f, axis=0)(grid)


def dominant_frequency(t: np.ndarray, f: np.ndarray) -> float:
    """Frequency (Hz) of the largest summed periodogram of the columns of f (n_t, m) sampled at
    times t (any spacing): the FFT peak of f linearly interpolated on a uniform grid at the median
    interval, refined by maximising the (non-uniform) periodogram between its neighbouring bins."""
    dt = float(np.median(np.diff(t)))
    tu = t[0] + dt * np.arange(int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
    g = np.stack([np.interp(tu, t, col) for col in f.T], -1)
    g -= g.mean(axis=0)
    power = (np.abs(np.fft.rfft(g, axis=0)) ** 2).sum(axis=1)
    freqs = np.fft.rfftfreq(tu.size, dt)
    k = int(np.argmax(power[1:])) + 1
    df = freqs[1]
    h = f - f.mean(axis=0)

    def minus_power(nu: float) -> float:
        return -float((np.abs(np.exp(-2j * np.pi * nu * t) @ h) ** 2).sum())

    res = minimize_scalar(minus_power, bounds=(max(freqs[k] - df, 0.5 * df), freqs[k] + df))
    return float(res.x)


def raw_frequency(table: MidlineTable, n_grid: int | None = None) -> float:
    """:func:`dominant_frequency` of the unsmoothed curvature Δθ/Δs of every frame (Hz): the
    periodogram averages the noise out, so no spline is needed (and none is fitted)."""
    times, points, _ = _resample(table, n_grid)
    return dominant_frequency(times, np.diff(_tangent_angles(points), axis=1))


def _cycle_frame(
    t: np.ndarray, centroid: np.ndarray, axis: np.ndarray, t0: float, t1: float
) -> tuple[np.ndarray, float]:
    """Unit swimming direction (2,) over [t0, t1] and the distance travelled (BL): the centroid's
    displacement, or the mean body axis when it does not translate (as :mod:`.swimming`)."""
    c0 = np.array([np.interp(t0, t, centroid[:, i]) for i in range(2)])
    c1 = np.array([np.interp(t1, t, centroid[:, i]) for i in range(2)])
    disp = c1 - c0
    dist = float(np.hypot(*disp))
    if dist >= STILL:
        return disp / dist, dist
    return axis / np.hypot(*axis), dist


def analyse_midline(
    table: MidlineTable,
    *,
    frequency: float | None = None,
    noise: float | None = None,
    n_grid: int | None = None,
    start: float = 0.1,
) -> dict[str, Any]:
    """The wave and swimming analysis of a midline (module docstring); units: KINEMATICS_UNITS.

    Returns the scalars of :data:`KINEMATICS_UNITS` and the arrays ``s`` (n_grid,) BL,
    ``amplitude`` (n_grid,) BL (the lateral envelope), ``s_wave`` (n_region,) BL and
    ``t_convex``, ``t_concave`` (n_region,) s (passage times in the last cycle). ``start``: the
    region's head end (BL; the model's is head_fraction = 0.1).
    """
    estimated = frequency is None
    f = raw_frequency(table, n_grid) if frequency is None else frequency
    period = 1.0 / f
    t_all = table.frames(min_points=6)[0]
    t1 = float(t_all[-1])
    t0 = t1 - period
    if t0 < t_all[0] - 1e-9:
        raise ValueError(f"the midline covers {t1 - t_all[0]:.4g} s, less than one cycle")
    # the frames of the last cycle and a quarter of a cycle before it (the spline's margin)
    fld = curvature_field(table, n_grid=n_grid, noise=noise, t_from=t0 - 0.25 * period)
    t = fld.time
    gaps = np.diff(t_all)
    dt = float(np.median(gaps))
    grid = t1 - dt * np.arange(int(math.floor((t1 - t[0]) / dt + 1e-9)) + 1)[::-1]
    kappa = _in_time(t, fld.kappa, grid)
    s_in = fld.s[1:-1]
    region = np.flatnonzero(s_in >= start - 1e-12)
    if region.size < 3:
        raise ValueError(f"{region.size} grid points at s >= {start} BL: no waves")
    s = s_in[region]
    times = {
        k: extremum_times(grid, kappa[:, region], t0, t1, maximum=k == "convex")
        for k in ("convex", "concave")
    }
    c = {k: wave_speed(s, v, period) for k, v in times.items()}
    r2 = {k: fit_r2(s, v, period) for k, v in times.items()}
    c_mean = 0.5 * (c["convex"] + c["concave"])
    centroid = fld.points.mean(axis=1)  # (n_frames, 2): uniform grid, so the arclength mean
    w = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    axis = np.mean(fld.points[w, 0] - fld.points[w, -1], axis=0)
    e, dist = _cycle_frame(t, centroid, axis, t0, t1)
    lateral = (fld.points - centroid[:1, None, :]) @ np.array([-e[1], e[0]])  # (n_frames, n_grid)
    lat = _in_time(t, lateral, grid)
    wg = (grid >= t0 - 1e-9) & (grid <= t1 + 1e-9)
    amp = 0.5 * np.ptp(lat[wg], axis=0)
    speed = dist / period
    return {
        "frequency": f,
        "frequency_estimated": estimated,
        "body_length": fld.body_length,
        "n_frames": int(t_all.size),
        "n_grid": int(fld.s.size),
        "max_frame_gap": float(gaps.max()),
        "curvature_wave_speed": c_mean,
        "curvature_wave_speed_convex": c["convex"],
        "curvature_wave_speed_concave": c["concave"],
        "curvature_wave_r2": min(r2.values()),
        "curvature_wave_r2_convex": r2["convex"],
        "curvature_wave_r2_concave": r2["concave"],
        "wavelength": c_mean / f,
        "swim_speed": speed,
        "slip": speed / c_mean,
        "head_amplitude": float(amp[0]),
        "tail_amplitude": float(amp[-1]),
        "cycle_start_s": t0,
        "cycle_end_s": t1,
        "s": fld.s,
        "amplitude": amp,
        "s_wave": s,
        "t_convex": times["convex"],
        "t_concave": times["concave"],
    }
