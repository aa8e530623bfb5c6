"""Muscle-only protocols (spec §5): isometric tetanus, sinusoidal length change, work loops, fitting.

Each protocol integrates the muscle model of :mod:`anguilliform.model.muscle` alone, with the preparation
length L(t) (m) and its rate V(t) (m/s) prescribed and the stimulus a list of on-windows (s). The
integrator stops and restarts at every stimulus switch. Results are xarray Datasets in SI units;
the CSV trace format (for ``muscle fit``) uses the source's units: time (s), length (mm),
stimulus (0/1), force (mN/mm², i.e. the stress P).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline
from scipy.optimize import least_squares

from .._io import atomic_path
from ..model.muscle import MuscleParameters, _muscle_point, force_length_factor, muscle_parameters
from ..units import MM, MN_PER_MM2

__all__ = [
    "FitResult",
    "Trace",
    "fit_muscle",
    "isometric",
    "read_traces",
    "run_muscle",
    "sine",
    "work_loop",
    "write_traces",
]

Windows = Sequence[tuple[float, float]]


def _stim_at(t: float, windows: Windows) -> float:
    return 1.0 if any(a <= t < b for a, b in windows) else 0.0


def run_muscle(
    params: MuscleParameters,
    t: np.ndarray,
    length: Callable[[float], float] | float,
    velocity: Callable[[float], float] | float,
    windows: Windows,
    *,
    rtol: float = 1e-9,
    atol: float = 1e-12,
) -> xr.Dataset:
    """Integrate one muscle under prescribed length and stimulus.

    Parameters
    ----------
    params
        Muscle parameters (SI).
    t
        Output times (s), shape (n_t,), increasing, starting at the initial time (rest state).
    length, velocity
        L(t) (m) and V(t) = dL/dt (m/s), callables or constants.
    windows
        Stimulus on-intervals [(t_on, t_off), ...] (s).

    Returns
    -------
    Dataset with ``calcium_free``, ``calcium_bound``, ``stress`` (Pa), ``length`` (m),
    ``velocity`` (m/s), ``stimulus``, ``force_length_factor`` over ``time``.
    """
    t = np.asarray(t, dtype=float)
    Lf = length if callable(length) else (lambda _t, v=float(length): v)
    Vf = velocity if callable(velocity) else (lambda _t, v=float(velocity): v)
    par = params.as_array()
    scale = np.array([1.0, 1.0, params.P0 or 1.0])
    switches = sorted({x for w in windows for x in w if t[0] < x < t[-1]})
    edges = [t[0], *switches, t[-1]]
    y = np.zeros(3)
    out = np.empty((3, t.size))
    out[:, 0] = y
    for a, b in itertools.pairwise(edges):
        stim = _stim_at(0.5 * (a + b), windows)

        def fun(tt: float, yy: np.ndarray, stim: float = stim) -> np.ndarray:
            return np.array(_muscle_point(yy[0], yy[1], yy[2], Lf(tt), Vf(tt), stim, par))

        sel = (t > a) & (t <= b)
        t_eval = np.concatenate([t[sel], [b]]) if not sel.any() or t[sel][-1] < b else t[sel]
        sol = solve_ivp(fun, (a, b), y, method="RK45", t_eval=t_eval, rtol=rtol, atol=atol * scale)
        if sol.status < 0 or not np.isfinite(sol.y).all():
            raise RuntimeError(
                f"muscle integration failed at t = {a:.6g}..{b:.6g} s: {sol.message}"
            )
        out[:, sel] = sol.y[:, : int(sel.sum())]
        y = sol.y[:, -1]
    L = np.array([Lf(x) for x in t])
    V = np.array([Vf(x) for x in t])
    stim_t = np.array([_stim_at(x, windows) for x in t])  # (n_times,)
    lam = force_length_factor(L, out[2], par)
    return xr.Dataset(
        {
            "calcium_free": ("time", out[0], {"units": "1", "long_name": "free calcium Ca"}),
            "calcium_bound": (
                "time",
                out[1],
                {"units": "1", "long_name": "filament-bound calcium Caf"},
            ),
            "stress": ("time", out[2], {"units": "Pa", "long_name": "muscle stress P"}),
            "length": ("time", L, {"units": "m", "long_name": "muscle length"}),
            "velocity": ("time", V, {"units": "m/s", "long_name": "lengthening rate"}),
            "stimulus": ("time", stim_t, {"units": "1", "long_name": "stimulus on (1) / off (0)"}),
            "force_length_factor": ("time", lam, {"units": "1", "long_name": "lambda(l_c)"}),
        },
        coords={"time": ("time", t, {"units": "s", "long_name": "time", "standard_name": "time"})},
    )


def isometric(
    params: MuscleParameters | None = None,
    lengths_mm: Sequence[float] = (2.575, 2.7, 2.825),
    *,
    tetanus: float = 0.36,
    duration: float = 1.0,
    dt: float = 1e-3,
) -> xr.Dataset:
    """Isometric tetanus (stimulus on for ``tetanus`` s from t = 0) at several lengths [Fig. 5 left].

    Returns a Dataset over (length, time); ``length`` coordinate in m.
    """
    params = params or muscle_parameters("sine")
    t = dt * np.arange(int(round(duration / dt)) + 1)
    runs = [run_muscle(params, t, L * MM, 0.0, [(0.0, tetanus)]) for L in lengths_mm]
    ds = xr.concat([r.drop_vars("length") for r in runs], dim="length")
    ds = ds.assign_coords(
        length=("length", np.asarray(lengths_mm) * MM, {"units": "m", "long_name": "held length"})
    )
    ds.attrs.update(protocol="isometric", tetanus_s=tetanus, parameters=repr(params))
    return ds


def _sine_windows(
    phase: float, duty: float, freq: float, n_cycles: int
) -> list[tuple[float, float]]:
    return [((k + phase) / freq, (k + phase + duty) / freq) for k in range(-1, n_cycles + 1)]


def sine(
    params: MuscleParameters | None = None,
    phases: Sequence[float] = (0.1,),
    *,
    amplitude_mm: float = 0.125,
    frequency: float = 1.0,
    duty: float = 0.36,
    n_cycles: int = 3,
    dt: float = 1e-3,
) -> xr.Dataset:
    """Sinusoidal length change L = L0 + A sin(2π f t) with stimulus for ``duty`` of each cycle
    starting at ``phase`` (fraction of the cycle after the mid-length, lengthening crossing)
    [Fig. 5 right, Fig. 7]. Runs ``n_cycles`` cycles; the last is the periodic state.

    Returns a Dataset over (phase, time) with the per-cycle net work ``work`` (J/m², per unit
    cross-section: −∮ P dL) of the last cycle.
    """
    params = params or muscle_parameters("sine")
    amp = amplitude_mm * MM
    w = 2 * np.pi * frequency
    t = dt * np.arange(int(round(n_cycles / frequency / dt)) + 1)

    def L(tt: float) -> float:
        return params.L0 + amp * np.sin(w * tt)

    def V(tt: float) -> float:
        return amp * w * np.cos(w * tt)

    runs = []
    for ph in phases:
        wins = [(max(a, 0.0), b) for a, b in _sine_windows(ph, duty, frequency, n_cycles) if b > 0]
        runs.append(run_muscle(params, t, L, V, wins))
    ds = xr.concat(runs, dim="phase").assign_coords(
        phase=(
            "phase",
            np.asarray(phases, float),
            {"units": "1", "long_name": "stimulus phase, fraction of a cycle after mid-length"},
        )
    )
    last = ds.time >= (n_cycles - 1) / frequency - 1e-12
    power = -(ds.stress * ds.velocity).where(last, 0.0)
    ds["work"] = (
        ("phase",),
        np.trapezoid(power.values, ds.time.values, axis=-1),
        {"units": "J/m^2", "long_name": "net work per cycle per unit area, last cycle"},
    )
    ds.attrs.update(protocol="sine", amplitude_m=amp, frequency_hz=frequency, duty=duty)
    return ds


def work_loop(
    params: MuscleParameters | None = None,
    n_phases: int = 20,
    **kwargs: float,
) -> xr.Dataset:
    """Net work per cycle against stimulus phase (the sine protocol at ``n_phases`` phases)."""
    phases = np.arange(n_phases) / n_phases
    return sine(params, phases, **kwargs)  # type: ignore[arg-type]


# ---- traces and fitting ---------------------------------------------------------------------


@dataclass(frozen=True)
class Trace:
    """A recorded (or synthetic) force trace, SI units; arrays of shape (n_t,)."""

    time: np.ndarray  # s
    length: np.ndarray  # m
    stimulus: np.ndarray  # 0 or 1
    stress: np.ndarray  # Pa

    def windows(self) -> list[tuple[float, float]]:
        """Stimulus on-windows: from the first sample that is on to the first that is off."""
        on = self.stimulus > 0.5
        edges = np.flatnonzero(np.diff(on.astype(int))) + 1
        wins: list[tuple[float, float]] = []
        start = float(self.time[0]) if on[0] else None
        for i in edges:
            if on[i]:
                start = float(self.time[i])
            elif start is not None:  # always: on and off edges alternate
                wins.append((start, float(self.time[i])))
                start = None
        if start is not None:
            wins.append((start, float(self.time[-1]) + 1.0))
        return wins


def dataset_traces(ds: xr.Dataset) -> list[Trace]:
    """Traces from a protocol Dataset (isometric over length, sine over phase)."""
    dim = "length" if "length" in ds.dims else "phase" if "phase" in ds.dims else None
    items = [ds.isel({dim: i}) for i in range(ds.sizes[dim])] if dim else [ds]
    out = []
    for d in items:
        L = np.broadcast_to(d["length"].values, d.time.shape).astype(float)
        out.append(Trace(d.time.values, L, d.stimulus.values, d.stress.values))
    return out


def write_traces(traces: Sequence[Trace], stem: Path) -> list[Path]:
    """Write CSV files ``stem_<i>.csv`` with columns time (s), length (mm), stimulus, force (mN/mm²)."""
    paths = []
    for i, tr in enumerate(traces):
        p = Path(f"{stem}_{i}.csv")
        data = np.column_stack([tr.time, tr.length / MM, tr.stimulus, tr.stress / MN_PER_MM2])
        with atomic_path(p) as tmp:
            np.savetxt(
                tmp,
                data,
                delimiter=",",
                header="time_s,length_mm,stimulus,force_mN_per_mm2",
                comments="",
                fmt="%.10g",
            )
        paths.append(p)
    return paths


def read_traces(paths: Sequence[str | Path]) -> list[Trace]:
    """Read CSV traces (header row; columns time s, length mm, stimulus 0/1, force mN/mm²)."""
    out = []
    for p in paths:
        a = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
        if a.shape[1] != 4:
            raise ValueError(
                f"{p}: expected 4 columns (time, length, stimulus, force), got {a.shape[1]}"
            )
        if np.any(np.diff(a[:, 0]) <= 0):
            raise ValueError(f"{p}: time column must be strictly increasing")
        out.append(Trace(a[:, 0], a[:, 1] * MM, a[:, 2], a[:, 3] * MN_PER_MM2))
    return out


def simulate_trace(params: MuscleParameters, trace: Trace) -> np.ndarray:
    """Model stress (Pa) along a trace's time, length and stimulus."""
    spline = CubicSpline(trace.time, trace.length)
    dspline = spline.derivative()
    ds = run_muscle(
        params,
        trace.time,
        lambda t: float(spline(t)),
        lambda t: float(dspline(t)),
        trace.windows(),
        rtol=1e-8,
        atol=1e-11,
    )
    return ds.stress.values


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_muscle`."""

    names: tuple[str, ...]
    values: np.ndarray  # fitted values (SI)
    stderr: np.ndarray  # approximate standard errors from the Jacobian (SI)
    residual_norm: float  # ||model - data||_2 (Pa)
    params: MuscleParameters  # the full fitted parameter set
    success: bool
    message: str
    nfev: int


def fit_muscle(
    traces: Sequence[Trace],
    names: Sequence[str] = ("k1", "k2", "k3", "k4"),
    *,
    base: MuscleParameters | None = None,
    start: dict[str, float] | None = None,
) -> FitResult:
    """Least-squares fit of the named (positive) parameters to force traces (scipy ``least_squares``).

    Parameters are fitted in log space; standard errors are s·sqrt(diag((JᵀJ)⁻¹)) mapped back, with
    s² = SSR/(n − p).
    """
    base = base or muscle_parameters("sine")
    names = tuple(names)
    valid = {"k1", "k2", "k3", "k4", "k5", "P0", "mu_s", "alpha_m", "alpha_p", "alpha_max"}
    bad = [n for n in names if n not in valid]
    if bad:
        raise ValueError(
            f"--params {','.join(bad)}: cannot be fitted (choose from {sorted(valid)})"
        )
    x0 = np.log([float((start or {}).get(n, getattr(base, n))) for n in names])
    data = np.concatenate([tr.stress for tr in traces])
    scale = max(float(np.max(abs(data))), 1e-12)

    def resid(logx: np.ndarray) -> np.ndarray:
        p = base.with_(**dict(zip(names, np.exp(logx), strict=True)))
        model = np.concatenate([simulate_trace(p, tr) for tr in traces])
        return (model - data) / scale

    sol = least_squares(resid, x0, method="trf", x_scale=1.0, diff_step=1e-6)
    vals = np.exp(sol.x)
    n, k = data.size, len(names)
    s2 = float(np.sum(sol.fun**2)) / max(n - k, 1)
    jtj = sol.jac.T @ sol.jac
    cov = np.linalg.pinv(jtj) * s2
    stderr = vals * np.sqrt(np.clip(np.diag(cov), 0, None))
    fitted = base.with_(**dict(zip(names, vals, strict=True)))
    return FitResult(
        names,
        vals,
        stderr,
        float(np.linalg.norm(sol.fun) * scale),
        fitted,
        bool(sol.success),
        str(sol.message),
        int(sol.nfev),
    )
