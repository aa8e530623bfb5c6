"""Integration of the swimmer (compiled dopri5/rkc, or a ``scipy.integrate.solve_ivp`` method), and
the result object.

The run is cut into segments at every cycle boundary and, for the muscle drive, at every activation
switching time (spec §6), so no integrator steps across a discontinuity of the stimulus.
"""

from __future__ import annotations

import math
import os
import time as _time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline

from ._reference import reference_rhs
from ._version import __version__
from .config import Config, _build
from .model import Swimmer, state_labels

__all__ = ["Result", "SimulationError", "open_result", "simulate"]

_COMPILED = ("dopri5", "rkc", "rosw")  # the compiled integrators of ``_integrate``


class SimulationError(RuntimeError):
    """The integration failed or a quantity became non-finite.

    Attributes
    ----------
    time : float
        Simulated time (s) at which the failure was detected.
    quantity : str
        The state entry (or its derivative) that went non-finite, or the solver's message.
    partial : Result | None
        The result up to the last good output sample.
    """

    def __init__(self, message: str, time: float, quantity: str, partial: Result | None):
        super().__init__(message)
        self.time = time
        self.quantity = quantity
        self.partial = partial


@dataclass
class Result:
    """The outcome of :func:`simulate`: an xarray Dataset plus solver statistics.

    ``dataset`` has dims ``time``, ``link``, ``joint`` (and ``side`` for muscles); its attributes hold
    the configuration as TOML (``config``), the package version and the solver statistics.
    """

    dataset: xr.Dataset
    config: Config

    @property
    def status(self) -> int:
        return int(self.dataset.attrs["status"])

    @property
    def message(self) -> str:
        return str(self.dataset.attrs["message"])

    @property
    def nfev(self) -> int:
        return int(self.dataset.attrs["nfev"])

    @property
    def wall_time(self) -> float:
        return float(self.dataset.attrs["wall_time_s"])

    def metrics(self) -> dict[str, Any]:
        """Scalar metrics of the run (see :func:`anguilliform.analysis.compute_metrics`)."""
        from .analysis import compute_metrics

        return compute_metrics(self.dataset, self.config)

    def to_netcdf(self, path: str | Path) -> Path:
        """Write the dataset to NetCDF (h5netcdf), atomically: a crash leaves no half file."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        self.dataset.to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, path)
        return path


def open_result(path: str | Path) -> Result:
    """Read a result file written by :meth:`Result.to_netcdf`."""
    ds = xr.load_dataset(path, engine="h5netcdf")
    if "config" not in ds.attrs:
        raise ValueError(f"{path}: not an anguilliform result (no 'config' attribute)")
    cfg = _build(tomllib.loads(ds.attrs["config"]), source=str(ds.attrs.get("name", "custom")))
    return Result(ds, cfg)


def _segment_breaks(sw: Swimmer, t_end: float, t_start: float = 0.0) -> np.ndarray:
    period = 1.0 / sw.config.frequency
    cycles = period * np.arange(1, int(math.floor(t_end / period + 1e-9)) + 1)
    pts = [cycles]
    if sw.n_act and not sw.cpg:  # the CPG's switches are state-dependent: found by step control
        pts.append(sw.activation.switch_times(t_end))
    t = np.unique(np.concatenate([*pts, [t_end]]))
    t = t[(t > t_start + 1e-12) & (t <= t_end)]
    keep = np.concatenate([np.diff(t) > 1e-9, [True]])  # drop near-duplicates, keep t_end
    return t[keep]


def simulate(
    config: Config,
    *,
    progress: bool = False,
    output: str | Path | None = None,
    initial_state: np.ndarray | None = None,
    reference: bool = False,
    t_start: float = 0.0,
) -> Result:
    """Integrate the swimmer of ``config`` from rest (or from ``initial_state``).

    Parameters
    ----------
    config
        A validated :class:`~anguilliform.config.Config`.
    progress
        Show a rich progress bar over simulated time.
    output
        If given, the result is written there (NetCDF); on failure the partial result is written.
    initial_state
        State vector, layout of :mod:`anguilliform._kernels` (default: straight, at rest).
    t_start
        Initial time (s), with ``initial_state`` to continue a run (e.g. after a perturbation);
        the run ends at ``simulation.t_end``.
    reference
        Use the plain numpy right-hand side of :mod:`anguilliform._reference` (dense Lagrange
        solve) with a solve_ivp method ('dopri5'/'auto' become DOP853): slow, for verification.

    Raises
    ------
    SimulationError
        When the solver fails or the state becomes non-finite; names the time and the quantity.
    """
    sw = Swimmer.from_config(config)
    sim = config.simulation
    t_end = sim.t_end
    y = sw.initial_state() if initial_state is None else np.array(initial_state, dtype=float)
    if y.shape != (sw.n_state,):
        raise ValueError(f"initial_state has shape {y.shape}: expected ({sw.n_state},)")
    if not 0.0 <= t_start < t_end:
        raise ValueError(f"t_start = {t_start}: must be in [0, simulation.t_end = {t_end})")
    n_out = int(math.floor((t_end - t_start) / sim.output_interval + 1e-9))
    t_out = t_start + sim.output_interval * np.arange(n_out + 1)
    if t_end - t_out[-1] > 1e-9:
        t_out = np.append(t_out, t_end)
    breaks = _segment_breaks(sw, t_end, t_start)
    period = 1.0 / config.frequency
    atol = sw.atol_vector()
    method = sw.solver_method()
    if reference and method in _COMPILED:
        method = "DOP853"
    diag_method = "RK45" if method in _COMPILED else method
    np.zeros(2 * sw.n_act)
    h_prev = 0.0

    ts: list[np.ndarray] = [np.array([t_start])]
    ys: list[np.ndarray] = [y[:, None]]
    stats = {"nfev": 0, "njev": 0, "nlu": 0, "segments": 0}
    com_cycles = [_com(sw, y)]
    speeds: list[float] = []
    steady = False
    t0 = t_start
    wall0 = _time.perf_counter()
    bar = _Progress(t_end) if progress else None
    error: SimulationError | None = None
    try:
        starts = np.concatenate([[t_start], breaks[:-1]])
        if sw.n_act:
            stims = sw.activation.stimulus(0.5 * (starts + breaks)).reshape(breaks.size, -1)
        else:
            stims = np.zeros((breaks.size, 0))
        lo = np.searchsorted(t_out, starts + 1e-12, side="right")
        hi = np.searchsorted(t_out, breaks - 1e-12, side="left")
        for i_seg, t1 in enumerate(breaks):
            stim = stims[i_seg]
            fun = reference_rhs(sw, stim) if reference else None
            inside = t_out[lo[i_seg] : hi[i_seg]]
            t_eval = np.append(inside, t1)
            sol = _segment(sw, method, fun, stim, t0, t1, y, t_eval, atol, h_prev)
            h_prev = sol.h_last
            stats["nfev"] += sol.nfev
            stats["njev"] += sol.njev
            stats["nlu"] += sol.nlu
            stats["segments"] += 1
            good = np.isfinite(sol.y).all(axis=0)
            if sol.status < 0 or not good.all() or sol.t.size != t_eval.size:
                fun = fun or sw.rhs_segment(stim)
                error = _diagnose(sw, fun, diag_method, t0, t1, y, sol, good)
                n_ok = int(np.argmin(good)) if not good.all() else sol.t.size
                n_ok = min(n_ok, inside.size)  # the segment end t1 is stored only if on the grid
                ts.append(sol.t[:n_ok])
                ys.append(sol.y[:, :n_ok])
                break
            y = sol.y[:, -1].copy()
            k = np.searchsorted(t_out, t1)
            n_keep = inside.size + int(k < t_out.size and abs(t_out[k] - t1) < 1e-9)
            ts.append(sol.t[:n_keep])
            ys.append(sol.y[:, :n_keep])
            if bar:
                bar.update(t1)
            t0 = float(t1)
            if abs(t1 / period - round(t1 / period)) < 1e-9:  # a cycle boundary
                com_cycles.append(_com(sw, y))
                speeds.append(float(np.hypot(*(com_cycles[-1] - com_cycles[-2]))) / period)
                if sim.stop == "steady" and len(speeds) >= 3:
                    v1, v2 = speeds[-2], speeds[-1]
                    if abs(v2 - v1) <= sim.steady_tolerance * abs(v2):
                        steady = True
                        break
    finally:
        if bar:
            bar.close()
    wall = _time.perf_counter() - wall0
    T = np.concatenate(ts)
    Y = np.concatenate(ys, axis=1)
    attrs = {
        "status": -1 if error else 0,
        "message": str(error) if error else "simulation finished",
        "method": method,
        "nfev": stats["nfev"],
        "njev": stats["njev"],
        "nlu": stats["nlu"],
        "n_segments": stats["segments"],
        "wall_time_s": wall,
        "steady_reached": int(steady),
        "cycle_speeds_m_per_s": np.asarray(speeds, dtype=float),
    }
    ds = build_dataset(sw, T, Y, attrs)
    if error is None and sw.muscle_driven:
        from .analysis import per_joint_arrays

        ds = per_joint_arrays(ds, config)
    result = Result(ds, config)
    if output is not None:
        result.to_netcdf(output)
    if error is not None:
        error.partial = result
        raise error
    return result


@dataclass
class _Segment:
    t: np.ndarray
    y: np.ndarray
    status: int
    message: str
    nfev: int
    njev: int = 0
    nlu: int = 0
    h_last: float = 0.0


def _segment(
    sw: Swimmer, method: str, fun: Callable | None, stim: np.ndarray, t0: float, t1: float, y0: np.ndarray,
    t_eval: np.ndarray, atol: np.ndarray, h_prev: float,
) -> _Segment:  # fmt: skip
    """Integrate one segment with a compiled method (dopri5, rkc, rosw) or a solve_ivp method."""
    from ._integrate import TOO_MANY_STEPS, dopri5, fd_jacobian, initial_step, rkc, rosw

    sim = sw.config.simulation
    args = sw.kernel_args(stim)
    if method in _COMPILED:
        stepper = {"dopri5": dopri5, "rkc": rkc, "rosw": rosw}[method]
        if h_prev <= 0.0 and method != "rkc":
            h_prev = initial_step(fun or sw.rhs_segment(stim), t0, y0, sim.rtol, atol)
        Y, _, h_last, nfev, status, t_fail = stepper(
            t0, t1, y0, t_eval, sim.rtol, atol, h_prev, sim.max_step, args
        )
        if status != 0:
            n_ok = int(np.searchsorted(t_eval, t_fail, side="right"))
            why = "step limit reached" if status == TOO_MANY_STEPS else "step size underflow"
            return _Segment(t_eval[:n_ok], Y[:, :n_ok], -1, f"{why} at t = {t_fail:.6g} s", nfev)
        return _Segment(t_eval, Y, 0, "ok", nfev, h_last=h_last)
    from scipy.integrate import solve_ivp  # only for the solve_ivp methods (import cost ~0.5 s)

    fun = fun or sw.rhs_segment(stim)
    kw: dict[str, Any] = {}
    if method in ("Radau", "BDF", "LSODA") and fun.__module__ != "anguilliform._reference":
        kw["jac"] = lambda t, y: fd_jacobian(t, y, fun(t, y), args)
    sol = solve_ivp(fun, (t0, t1), y0, method=method, t_eval=t_eval, rtol=sim.rtol, atol=atol,
                    max_step=sim.max_step, **kw)  # fmt: skip
    return _Segment(sol.t, sol.y, sol.status, sol.message, sol.nfev, sol.njev, sol.nlu)


def _com(sw: Swimmer, y: np.ndarray) -> np.ndarray:
    x, yy, _, _ = sw.kinematics(y)
    m = sw.mass
    return np.array([np.sum(m * x), np.sum(m * yy)]) / m.sum()


def _diagnose(
    sw: Swimmer, fun: Callable, method: str, t0: float, t1: float, y0: np.ndarray, sol: Any,
    good: np.ndarray,
) -> SimulationError:  # fmt: skip
    """Rerun the failed segment recording the first non-finite state or derivative."""
    from scipy.integrate import solve_ivp

    labels = state_labels(sw)
    found: dict[str, Any] = {}

    def watch(t: float, y: np.ndarray) -> np.ndarray:
        dy = fun(t, y)
        if not found:
            for name, arr in (("state", y), ("rate of change of", dy)):
                bad = ~np.isfinite(arr)
                if bad.any():
                    found.update(t=t, what=f"{name} {labels[int(np.argmax(bad))]}")
                    break
        return dy

    sim = sw.config.simulation
    solve_ivp(watch, (t0, t1), y0, method=method, rtol=sim.rtol, atol=sw.atol_vector(),
              max_step=sim.max_step)  # fmt: skip
    if found:
        t, what = found["t"], found["what"]
        msg = f"non-finite value at t = {t:.6g} s: {what} (integrating {t0:.6g} s -> {t1:.6g} s)"
    else:
        bad_t = sol.t[int(np.argmin(good))] if not good.all() else (sol.t[-1] if sol.t.size else t0)
        t, what = float(bad_t), "solver"
        msg = f"solver failed at t ~ {t:.6g} s ({sol.message}); no non-finite value was seen"
    return SimulationError(msg, float(t), what, None)


class _Progress:
    """A rich progress bar over simulated time; appears only for runs longer than ~2 s of wall time."""

    def __init__(self, t_end: float):
        from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

        self._p = Progress(
            TextColumn("simulating"), BarColumn(), TextColumn("{task.completed:.2f}/{task.total:.2f} s"),
            TimeRemainingColumn(), transient=True,
        )  # fmt: skip
        self._task = self._p.add_task("sim", total=t_end)
        self._start = _time.perf_counter()
        self._started = False

    def update(self, t: float) -> None:
        if not self._started and _time.perf_counter() - self._start > 1.0:
            self._p.start()
            self._started = True
        self._p.update(self._task, completed=t)

    def close(self) -> None:
        if self._started:
            self._p.stop()


def build_dataset(sw: Swimmer, T: np.ndarray, Y: np.ndarray, attrs: dict[str, Any]) -> xr.Dataset:
    """Labelled arrays of a run: T (n_t,) output times, Y (n_state, n_t) states."""
    n, h = sw.n, sw.h
    st = sw.unpack(Y)
    phi = st["phi"].T  # (n_t, N)
    om = st["omega"].T
    c, s = np.cos(phi), np.sin(phi)
    step_x = 0.5 * h * (c[:, :-1] + c[:, 1:])
    step_y = 0.5 * h * (s[:, :-1] + s[:, 1:])
    zeros = np.zeros((phi.shape[0], 1))
    x = st["x1"][:, None] + np.concatenate([zeros, np.cumsum(step_x, axis=1)], axis=1)
    y = st["y1"][:, None] + np.concatenate([zeros, np.cumsum(step_y, axis=1)], axis=1)
    vstep_x = -0.5 * h * (s[:, :-1] * om[:, :-1] + s[:, 1:] * om[:, 1:])
    vstep_y = 0.5 * h * (c[:, :-1] * om[:, :-1] + c[:, 1:] * om[:, 1:])
    vx = st["vx1"][:, None] + np.concatenate([zeros, np.cumsum(vstep_x, axis=1)], axis=1)
    vy = st["vy1"][:, None] + np.concatenate([zeros, np.cumsum(vstep_y, axis=1)], axis=1)
    m = sw.mass
    psi = np.diff(phi, axis=1)
    dpsi = np.diff(om, axis=1)
    # curvature by cubic spline of the link angles (spec §9)
    curv = CubicSpline(sw.s_link, phi, axis=1)(sw.s_joint, 1) if n >= 4 else psi / h
    kappa_pref = sw.preferred_curvature_series(T, Y)
    kinetic = 0.5 * ((m * (vx**2 + vy**2)).sum(1) + (sw.inertia * om**2).sum(1))
    elastic = (sw.EI / (2 * h) * (psi - h * kappa_pref) ** 2).sum(1)
    data: dict[str, Any] = {
        "x": (("time", "link"), x, {"units": "m", "long_name": "link midpoint x"}),
        "y": (("time", "link"), y, {"units": "m", "long_name": "link midpoint y"}),
        "phi": (("time", "link"), phi, {"units": "rad", "long_name": "link angle"}),
        "vx": (("time", "link"), vx, {"units": "m/s"}),
        "vy": (("time", "link"), vy, {"units": "m/s"}),
        "omega": (("time", "link"), om, {"units": "rad/s", "long_name": "link angular velocity"}),
        "joint_angle": (("time", "joint"), psi, {"units": "rad"}),
        "curvature": (("time", "joint"), curv, {"units": "1/m", "long_name": "spline dphi/ds"}),
        "preferred_curvature": (("time", "joint"), kappa_pref, {"units": "1/m"}),
        "com_x": (("time",), (m * x).sum(1) / m.sum(), {"units": "m"}),
        "com_y": (("time",), (m * y).sum(1) / m.sum(), {"units": "m"}),
        "kinetic_energy": (("time",), kinetic, {"units": "J"}),
        "elastic_energy": (("time",), elastic, {"units": "J"}),
        "momentum_x": (("time",), (m * vx).sum(1), {"units": "kg m/s"}),
        "momentum_y": (("time",), (m * vy).sum(1), {"units": "kg m/s"}),
        "angular_momentum": (
            ("time",),
            (m * (x * vy - y * vx)).sum(1) + (sw.inertia * om).sum(1),
            {"units": "kg m^2/s", "long_name": "angular momentum about the origin"},
        ),
        "half_width": (("link",), sw.b_link, {"units": "m"}),
        "bending_stiffness": (("joint",), sw.EI, {"units": "N m^2"}),
    }
    if sw.muscle_driven:
        data.update(_muscle_variables(sw, T, Y, psi, dpsi))
    coords: dict[str, Any] = {
        "time": ("time", T, {"units": "s"}),
        "link": ("link", np.arange(1, n + 1)),
        "joint": ("joint", np.arange(1, n)),
        "s_link": ("link", sw.s_link, {"units": "m", "long_name": "arc length of link midpoint"}),
        "s_joint": ("joint", sw.s_joint, {"units": "m", "long_name": "arc length of joint"}),
    }
    if sw.muscle_driven:
        coords["side"] = ("side", ["left", "right"])
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(
        {
            "config": sw.config.to_toml(),
            "name": sw.config.name,
            "anguilliform_version": __version__,
            "spec": "McMillen, Williams & Holmes (2008), PLoS Comput Biol 4(8): e1000157",
            **attrs,
        }
    )
    return ds


def _muscle_variables(
    sw: Swimmer, T: np.ndarray, Y: np.ndarray, psi: np.ndarray, dpsi: np.ndarray,
) -> dict[str, Any]:  # fmt: skip
    nt, nj = psi.shape
    st = sw.unpack(Y)
    act = sw.active
    full = lambda: np.zeros((nt, 2, nj))
    ca, caf, p, stim, lm, vm, force = (full() for _ in range(7))
    if sw.n_act:
        ca[:, :, act] = np.moveaxis(st["calcium_free"], -1, 0)
        caf[:, :, act] = np.moveaxis(st["calcium_bound"], -1, 0)
        p[:, :, act] = np.moveaxis(st["stress"], -1, 0)
        if sw.cpg:
            cyc = st["cpg_phase"].T / (2 * np.pi)  # (n_t, n_act)
            d = sw.config.activation.duty
            for side, shift in ((0, 0.0), (1, 0.5)):
                c = cyc - shift
                stim[:, side, act] = ((c >= 0) & (c - np.floor(c) < d)).astype(float)
        else:
            stim[:, :, act] = sw.activation.stimulus(T)
        # force that produces each side's share of the preferred curvature (spec §9)
        force[:, :, act] = (sw.EI[act] / sw.arm) * sw.gain * p[:, :, act]
    # (S 36) mapped onto the preparation (spec §5), vectorised over time
    w = sw.b_joint / 2.0 if sw.config.muscle.arm == "half_width" else sw.b_joint.copy()
    L0, scale, h = sw.muscle.L0, sw.config.muscle.strain_scale, sw.h
    ch, sh = np.cos(psi / 2), np.sin(psi / 2)
    lm[:, 0] = L0 + scale * L0 * ((h * ch + 2 * w * sh) / h - 1)
    lm[:, 1] = L0 + scale * L0 * ((h * ch - 2 * w * sh) / h - 1)
    vm[:, 0] = scale * L0 * (-0.5 * h * sh + w * ch) * dpsi / h
    vm[:, 1] = scale * L0 * (-0.5 * h * sh - w * ch) * dpsi / h
    dims = ("time", "side", "joint")
    return {
        "activation": (dims, stim, {"long_name": "stimulus on (1) / off (0)"}),
        "calcium_free": (dims, ca, {"units": "1", "long_name": "free calcium Ca"}),
        "calcium_bound": (dims, caf, {"units": "1", "long_name": "filament-bound calcium Caf"}),
        "stress": (dims, p, {"units": "Pa", "long_name": "muscle stress P"}),
        "muscle_length": (
            dims,
            lm,
            {"units": "m", "long_name": "length mapped onto the preparation"},
        ),
        "muscle_velocity": (
            dims,
            vm,
            {"units": "m/s", "long_name": "lengthening rate (preparation)"},
        ),
        "muscle_force": (dims, force, {"units": "N", "long_name": "muscle force f_X of spec §9"}),
        "has_muscle": (("joint",), np.isin(np.arange(nj), act).astype(np.int8)),
        **_cpg_variables(sw, st, nt, nj),
    }


def _cpg_variables(sw: Swimmer, st: dict[str, np.ndarray], nt: int, nj: int) -> dict[str, Any]:
    if not sw.cpg:
        return {}
    ph = np.zeros((nt, nj))
    ph[:, sw.active] = st["cpg_phase"].T
    return {
        "cpg_phase": (
            ("time", "joint"),
            ph,
            {"units": "rad", "long_name": "oscillator phase (0 without muscle)"},
        )
    }
