"""Passage times of waves along the body and their speeds (spec §9), and :class:`RunWaves`: the
arrays of one run that the wave analyses read and the passage times they share.

Times in s, positions in m, speeds in m/s.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline

from ..config import Config
from ..model.activation import Activation
from .swimming import last_cycle

__all__ = [
    "RunWaves",
    "correlation",
    "extremum_times",
    "fit_r2",
    "harmonic_times",
    "line_slope",
    "local_wave_speed",
    "measured_onsets",
    "phase_crossings",
    "unwrap_times",
    "wave_speed",
]


def extremum_times(
    t: np.ndarray, f: np.ndarray, t0: float, t1: float, *, maximum: bool
) -> np.ndarray:
    """Time of the maximum (or minimum) of each column of f (n_t, n) within [t0, t1) (s).

    The sample extremum (the first, where several samples are equal) is refined by a parabola
    through it and its two neighbours: t_i + (Δt/2)(f_{i−1} − f_{i+1}) / (f_{i−1} − 2f_i + f_{i+1}),
    Δt = (t_{i+1} − t_{i−1})/2, where that parabola has a maximum (of ±f).
    """
    sign = 1.0 if maximum else -1.0
    idx = np.flatnonzero((t >= t0 - 1e-9) & (t < t1 - 1e-9))
    i = idx[np.argmax(sign * f[idx], axis=0)]  # per column, as np.argmax of each column
    cols = np.arange(f.shape[1])
    im, ip = np.maximum(i - 1, 0), np.minimum(i + 1, len(t) - 1)
    fm, f0, fp = sign * f[im, cols], sign * f[i, cols], sign * f[ip, cols]
    den = fm - 2 * f0 + fp
    dt = 0.5 * (t[ip] - t[im])
    refine = (i > 0) & (i < len(t) - 1) & (den < 0)  # an interior sample and a true maximum
    out = t[i]
    out[refine] = out[refine] + 0.5 * dt[refine] * (fm[refine] - fp[refine]) / den[refine]
    return out


def unwrap_times(times: np.ndarray, period: float) -> np.ndarray:
    """Shift times (1-D) by whole periods so that successive differences lie in (−T/2, T/2].

    Sequential (each shift depends on the shifted predecessor); on Python floats, whose ``round``
    is numpy's round-half-to-even, because numpy scalar arithmetic costs ~1 µs per operation.
    """
    out = np.asarray(times, dtype=float).tolist()
    for j in range(1, len(out)):
        q = (out[j] - out[j - 1]) / period
        out[j] -= period * (round(q) if math.isfinite(q) else q)  # nan/inf as np.round leaves them
    return np.array(out, dtype=float)


def line_slope(x: np.ndarray, y: np.ndarray) -> np.float64:
    """``np.polyfit(x, y, 1)[0]`` by numpy's own steps (the scaled Vandermonde matrix, ``lstsq``
    with polyfit's rcond, its RankWarning), so the same value to the bit (a numpy float, as
    there: 1 / 0 is inf with a warning), without the generic polynomial fit's checks: the wave
    analyses make some thirty of these fits per run."""
    x = np.asarray(x) + 0.0
    y = np.asarray(y) + 0.0
    lhs = np.vander(x, 2)
    scale = np.sqrt((lhs * lhs).sum(axis=0))
    lhs /= scale
    c, _, rank, _ = np.linalg.lstsq(lhs, y, len(x) * np.finfo(x.dtype).eps)
    if rank != 2:
        warnings.warn("Polyfit may be poorly conditioned", np.exceptions.RankWarning, stacklevel=2)
    return np.float64(c[0] / scale[0])


def correlation(x: np.ndarray, y: np.ndarray) -> float:
    """``np.corrcoef(x, y)[0, 1]`` by numpy's own steps (``np.cov`` with ddof 1, then the
    normalisation and the clip to [-1, 1]), so the same value to the bit (1-D x and y)."""
    X = np.concatenate((np.array(x, ndmin=2, dtype=float), np.array(y, ndmin=2, dtype=float)))
    X -= X.mean(axis=1)[:, None]
    c = np.dot(X, X.T.conj())
    c *= np.true_divide(1, X.shape[1] - 1)
    stddev = np.sqrt(np.diag(c).real)
    c /= stddev[:, None]
    c /= stddev[None, :]
    return float(np.clip(c[0, 1], -1, 1))


def wave_speed(s: np.ndarray, times: np.ndarray, period: float) -> float:
    """Speed (m/s) of a wave whose passage times at positions s are ``times``: slope of s vs t."""
    tt = unwrap_times(times, period)
    if np.ptp(tt) <= 1e-12 * period:  # e.g. a body settling into a static shape
        raise ValueError("every position passes at the same time: no travelling wave")
    return float(line_slope(tt, s))


def fit_r2(s: np.ndarray, times: np.ndarray, period: float) -> float:
    """Coefficient of determination R² of the straight-line fit of the (unwrapped) passage times
    on position: 1 for a wave travelling at one speed, near 0 when the passage times do not order
    along the body. The same for either direction of the regression (the squared correlation)."""
    tt = unwrap_times(times, period)
    if np.ptp(tt) <= 1e-12 * period or np.ptp(s) == 0:
        return 0.0
    r = correlation(s, tt)
    return r * r


def harmonic_times(t: np.ndarray, f: np.ndarray, t0: float, t1: float, period: float) -> np.ndarray:
    """Time (s) in [t0, t0 + T) of the maximum of each column's first Fourier harmonic over [t0, t1)."""
    w = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    coef = (f[w] * np.exp(2j * np.pi * t[w, None] / period)).sum(axis=0)
    return np.mod(np.angle(coef), 2 * np.pi) / (2 * np.pi) * period + t0


def phase_crossings(t: np.ndarray, theta: np.ndarray, t0: float) -> np.ndarray:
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


class RunWaves:
    """The arrays of one run that the wave analyses read, taken out of the dataset once, and what
    they compute from them, each computed once and kept.

    The wave analysis and its ten variants (:mod:`.waves`) differ in the positions they regress
    over, the cycle and the regression, not in the passage times at a position: those are
    computed per column, so they are computed once for every joint (or spline point) and cycle
    window and sliced. Keys are the exact window bounds (s): two analyses share a result only
    when they use the same window.
    """

    def __init__(self, ds: xr.Dataset, config: Config) -> None:
        self.dataset, self.config = ds, config
        self.period = 1.0 / config.frequency
        self._memo: dict[tuple, Any] = {}

    @property
    def t(self) -> np.ndarray:
        """Output times (s)."""
        return self.values("time")

    @property
    def s_joint(self) -> np.ndarray:
        """Arc length of every joint (m)."""
        return self.values("s_joint")

    def values(self, name: str) -> np.ndarray:
        """``dataset[name].values``, read once."""
        return self.memo(("values", name), lambda: self.dataset[name].values)

    def memo(self, key: tuple, compute: Callable[[], Any]) -> Any:
        """The value kept under ``key``, computed by ``compute()`` the first time (errors are
        not kept: they are raised again by computing again)."""
        if key not in self._memo:
            self._memo[key] = compute()
        return self._memo[key]

    def last_cycle(self) -> tuple[float, float]:
        """:func:`~.swimming.last_cycle` of the run (s)."""
        return self.memo(("last_cycle",), lambda: last_cycle(self.dataset, self.config))

    def field(self, points: tuple) -> tuple[np.ndarray, np.ndarray]:
        """Positions (m) and curvature (1/m, (n_t, n)): ``("joints",)`` the dataset's spline
        curvature at the joints; ``("spline", start, end, n)`` dφ/ds of the cubic spline of the
        link angles at n points on [start, end] l (spec §9)."""
        if points[0] == "joints":
            return self.s_joint, self.values("curvature")

        def spline() -> tuple[np.ndarray, np.ndarray]:
            _, start, end, n = points
            length = self.config.body.length
            s = np.linspace(start, end, n) * length
            n_link = self.dataset.sizes["link"]
            s_link = (np.arange(n_link) + 0.5) * (length / n_link)
            return s, CubicSpline(s_link, self.values("phi"), axis=1)(s, 1)

        return self.memo(("field", points), spline)

    def passage_times(self, points: tuple, timing: str, t0: float, t1: float) -> np.ndarray:
        """Passage times (s) at every position of ``field(points)`` over [t0, t1): the time of
        maximal (``convex``) or minimal (``concave``) curvature or of the first harmonic's maximum."""

        def compute() -> np.ndarray:
            kappa = self.field(points)[1]
            if timing == "harmonic":
                return harmonic_times(self.t, kappa, t0, t1, self.period)
            return extremum_times(self.t, kappa, t0, t1, maximum=timing == "convex")

        return self.memo(("passage", points, timing, t0, t1), compute)

    def activated(self) -> np.ndarray:
        """Indices of the joints with muscles (s ≥ head_fraction l): those with onsets."""
        head = self.config.activation.head_fraction * self.config.body.length
        return self.memo(("activated",), lambda: np.flatnonzero(self.s_joint >= head * (1 - 1e-12)))

    def onsets(self, t0: float) -> np.ndarray:
        """Left-side activation onsets (s) of :meth:`activated` joints in the cycle from t0: where
        the oscillator phase crosses a multiple of 2π (CPG), else from the activation model itself
        (exact switching times; the sampled field knows them only to one output interval)."""

        def compute() -> np.ndarray:
            if "cpg_phase" in self.dataset:
                return phase_crossings(self.t, self.values("cpg_phase")[:, self.activated()], t0)
            return Activation.from_config(self.config, self.s_joint).onset_times(t0)

        return self.memo(("onsets", t0), compute)
