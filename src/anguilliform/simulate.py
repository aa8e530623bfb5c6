"""Integration of the swimmer (compiled dopri5/rkc, or a ``scipy.integrate.solve_ivp`` method), and
the result object.

The run is cut into segments at every cycle boundary and, for the muscle drive, at every activation
switching time (spec §6), so no integrator steps across a discontinuity of the stimulus.
"""

from __future__ import annotations

import datetime as _dt
import math
import multiprocessing
import os
import signal
import threading
import time as _time
import tomllib
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline

from ._version import __version__
from .config import Config, _build
from .model.state import FINAL_STATE
from .model.swimmer import Swimmer, state_labels
from .numerics.reference import reference_rhs

__all__ = ["Result", "SimulationError", "SimulationInterrupted", "open_result", "simulate"]

# Result.status (dataset attribute ``status``)
FINISHED, FAILED, STEP_CAP, INTERRUPTED = 0, -1, -2, -3
# step attempts per call of the compiled integrators: the interrupt flag is checked between calls
# (a resumed call continues the same step sequence, so chunking does not change results)
_CHUNK_STEPS = 500
# right-hand-side evaluations allowed to the rerun that locates a failure (about a second)
_DIAGNOSIS_FEV = 20_000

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


class SimulationInterrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM arrived during :func:`simulate`; the run stopped cleanly.

    A subclass of :class:`KeyboardInterrupt`, not of :class:`SimulationError`, so that an
    interrupt keeps its usual meaning in library code: ``except SimulationError`` (or
    ``except Exception``) around a run does not swallow it, ``except KeyboardInterrupt`` catches it.

    Attributes
    ----------
    time : float
        Simulated time (s) reached.
    signum : int
        The signal (``signal.SIGINT`` or ``signal.SIGTERM``).
    partial : Result
        The result up to ``time`` (also written to ``output`` when one was given).
    """

    def __init__(self, message: str, time: float, signum: int, partial: Result | None):
        super().__init__(message)
        self.time = time
        self.signum = signum
        self.partial = partial


class _Signals:
    """While active, SIGINT and SIGTERM only set ``signum``; the run checks it between segments and
    between chunks of steps (a signal cannot interrupt compiled code). Installed only in the main
    thread of the main process (sweep and reproduce workers keep their own handling); signals
    that are ignored (SIG_IGN) stay ignored; the previous handlers are restored on exit."""

    def __init__(self, enabled: bool):
        self.signum = 0
        self._old: dict[int, Any] = {}
        self._enabled = (
            enabled
            and threading.current_thread() is threading.main_thread()
            and multiprocessing.parent_process() is None
        )

    def _handle(self, signum: int, frame: Any) -> None:
        self.signum = signum

    def __enter__(self) -> _Signals:
        if self._enabled:
            for sig in (signal.SIGINT, signal.SIGTERM):
                old = signal.getsignal(sig)
                if old is not signal.SIG_IGN:
                    self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old if old is not None else signal.SIG_DFL)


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
        """0 finished, -1 failed (non-finite or solver), -2 ``simulation.max_steps`` exceeded,
        -3 interrupted (SIGINT/SIGTERM); the last three only on partial results."""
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
        """Scalar metrics of the run (see :func:`anguilliform.analysis.metrics.compute_metrics`)."""
        from .analysis.metrics import compute_metrics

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


def output_size(config: Config) -> int:
    """Estimated size (bytes) of the result of ``config``: 8 bytes per stored value, with
    ``simulation.t_end / simulation.output_interval`` samples (an upper bound under stop='steady')."""
    sim = config.simulation
    n, nj = sim.n_links, sim.n_links - 1
    per_sample = 6 * n + 3 * nj + 8  # (time, link), (time, joint) and (time,) variables
    if config.muscle_driven:
        per_sample += 7 * 2 * nj + (nj if config.drive.kind == "cpg" else 0)
    n_samples = math.floor(sim.t_end / sim.output_interval) + 2
    return 8 * per_sample * n_samples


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
    handle_signals: bool = True,
    initial: Result | None = None,
) -> Result:
    """Integrate the swimmer of ``config`` from rest (or from ``initial_state``, or ``initial``).

    Parameters
    ----------
    config
        A validated :class:`~anguilliform.config.Config`.
    progress
        Show a rich progress bar over simulated time.
    output
        If given, the result is written there (NetCDF); on failure the partial result is written.
    initial_state
        State vector, layout of :mod:`anguilliform.model.kernels` (default: straight, at rest).
    t_start
        Initial time (s), with ``initial_state`` to continue a run (e.g. after a perturbation);
        the run ends at ``simulation.t_end``.
    reference
        Use the plain numpy right-hand side of :mod:`anguilliform.numerics.reference` (dense Lagrange
        solve) with a solve_ivp method ('dopri5'/'auto' become DOP853): slow, for verification.
    initial
        Restart: continue from the last state of this result (its full state, the CPG's filtered
        strain included, its last time and last solver step), up to ``simulation.t_end``. The
        configuration may differ from the result's (e.g. a lesion made mid-swim) as long as the
        state layout is the same. A run restarted at a cycle boundary equals the uninterrupted run
        (tests/test_restart.py).
    handle_signals
        In the main thread of the main process, SIGINT (Ctrl-C) and SIGTERM stop the run at the
        next chunk of solver steps (compiled code cannot be interrupted), the partial result is
        written to ``output`` and :class:`SimulationInterrupted` (a ``KeyboardInterrupt``) is
        raised. The previous handlers are restored afterwards. False: leave signals alone.

    Raises
    ------
    SimulationError
        When the solver fails, the state becomes non-finite or ``simulation.max_steps`` is
        exceeded; names the time and the quantity. ``partial`` is None if the initial state or
        its rate of change is not finite (nothing was integrated, nothing written).
    SimulationInterrupted
        On SIGINT or SIGTERM (see ``handle_signals``), with the partial result.
    """
    with _Signals(handle_signals) as signals:  # from the start: a signal during setup counts too
        return _run(config, progress, output, initial_state, reference, t_start, signals, initial)


def _run(
    config: Config, progress: bool, output: str | Path | None, initial_state: np.ndarray | None,
    reference: bool, t_start: float, signals: _Signals, initial: Result | None = None,
) -> Result:  # fmt: skip
    sw = Swimmer.from_config(config)
    sim = config.simulation
    t_end = sim.t_end
    h_prev = 0.0
    prior_speeds: list[float] = []
    if initial is not None:
        if initial_state is not None:
            raise ValueError("give initial_state or initial (a result to restart from), not both")
        initial_state = sw.layout.from_dataset(initial.dataset)
        t_start = float(initial.dataset["time"].values[-1])
        h_prev = float(initial.dataset.attrs.get("last_step_s", 0.0))
        prior = initial.dataset.attrs.get("cycle_speeds_m_per_s", [])
        prior_speeds = [float(v) for v in np.atleast_1d(prior)]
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
    starts = np.concatenate([[t_start], breaks[:-1]])
    if sw.n_act:
        stims = sw.activation.stimulus(0.5 * (starts + breaks)).reshape(breaks.size, -1)
    else:
        stims = np.zeros((breaks.size, 0))
    _check_initial(sw, t_start, y, sw.rhs_segment(stims[0]))
    period = 1.0 / config.frequency
    atol = sw.atol_vector()
    method = _solver_method(sw, t_start)
    if reference and method in _COMPILED:
        method = "DOP853"
    diag_method = "RK45" if method in _COMPILED else method

    ts: list[np.ndarray] = [np.array([t_start])]
    ys: list[np.ndarray] = [y[:, None]]
    stats = {"nfev": 0, "njev": 0, "nlu": 0, "segments": 0}
    com_cycles = [_com(sw, y)]
    speeds: list[float] = list(prior_speeds)
    steady = False
    t0 = t_start
    wall0 = _time.perf_counter()
    bar = _Progress(t_end) if progress else None
    error: SimulationError | None = None
    status = FINISHED
    try:
        lo = np.searchsorted(t_out, starts + 1e-12, side="right")
        hi = np.searchsorted(t_out, breaks - 1e-12, side="left")
        for i_seg, t1 in enumerate(breaks):
            if signals.signum:  # between segments (and before the first)
                status = INTERRUPTED
                break
            stim = stims[i_seg]
            fun = reference_rhs(sw, stim) if reference else None
            inside = t_out[lo[i_seg] : hi[i_seg]]
            t_eval = np.append(inside, t1)
            sol = _segment(sw, method, fun, stim, t0, t1, y, t_eval, atol, h_prev, signals)
            h_prev = sol.h_last
            stats["nfev"] += sol.nfev
            stats["njev"] += sol.njev
            stats["nlu"] += sol.nlu
            stats["segments"] += 1
            good = np.isfinite(sol.y).all(axis=0)
            if sol.status < 0 or not good.all() or sol.t.size != t_eval.size:
                if sol.status in (STEP_CAP, INTERRUPTED):
                    status = sol.status
                    t_at = float(sol.t_stop)
                    error = SimulationError(sol.message, t_at, "solver steps", None)
                else:
                    status = FAILED
                    fun = fun or sw.rhs_segment(stim)
                    error = _diagnose(sw, fun, diag_method, t0, t1, y, sol, good, signals)
                    if signals.signum:  # the signal came while diagnosing: it is an interrupt
                        status = INTERRUPTED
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
    if status == INTERRUPTED:
        error = SimulationError(
            f"interrupted by {signal.Signals(signals.signum).name} at t = {float(T[-1]):.6g} s",
            float(T[-1]), "signal", None,
        )  # fmt: skip
    attrs = {
        "status": status,
        "message": str(error) if error else "simulation finished",
        "method": method,
        "nfev": stats["nfev"],
        "njev": stats["njev"],
        "nlu": stats["nlu"],
        "n_segments": stats["segments"],
        "wall_time_s": wall,
        "steady_reached": int(steady),
        "cycle_speeds_m_per_s": np.asarray(speeds, dtype=float),
        "last_step_s": float(h_prev),
        "t_start_s": float(t_start),
    }
    ds = build_dataset(sw, T, Y, attrs)
    if error is None and sw.muscle_driven:
        from .analysis.metrics import per_joint_arrays

        ds = per_joint_arrays(ds, config)
    result = Result(ds, config)
    if error is None:
        _store_metrics(result)
    if output is not None:
        result.to_netcdf(output)
    if status == INTERRUPTED:
        raise SimulationInterrupted(str(error), float(T[-1]), signals.signum, result)
    if error is not None:
        error.partial = result
        raise error
    return result


def _check_initial(sw: Swimmer, t0: float, y: np.ndarray, fun: Callable) -> None:
    """Refuse a non-finite initial state or rate of change before integrating (names the entry)."""
    labels = state_labels(sw)
    with np.errstate(all="ignore"):
        dy = fun(t0, y) if np.isfinite(y).all() else y
    for what, arr in (("initial state {} = {}", y), ("initial rate of change d({})/dt = {}", dy)):
        bad = ~np.isfinite(arr)
        if bad.any():
            k = int(np.argmax(bad))
            msg = (
                f"{what.format(labels[k], arr[k])} at t = {t0:.6g} s is not finite "
                f"({int(bad.sum())} of {arr.size} entries): check the parameters"
            )
            raise SimulationError(msg, t0, labels[k], None)


def _solver_method(sw: Swimmer, t0: float) -> str:
    """``Swimmer.solver_method`` with a failed stiffness estimate turned into a SimulationError."""
    try:
        with np.errstate(all="ignore"):
            return sw.solver_method()
    except (np.linalg.LinAlgError, ValueError) as exc:
        msg = (
            f"simulation.method = 'auto': the stiffness estimate at t = {t0:.6g} s failed ({exc}); "
            "the Jacobian is not finite: check body.young_modulus, body.damping and the masses"
        )
        raise SimulationError(msg, t0, "Jacobian", None) from None


def _store_metrics(result: Result) -> None:
    """The run's scalar metrics as attributes ``metric_<name>`` (None omitted, bools as 0/1)."""
    import json

    from .analysis.metrics import METRIC_UNITS

    try:  # a convenience for the file: warnings (e.g. no wave to fit) are the caller's to see
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            metrics = result.metrics()
    except (ValueError, TypeError, np.linalg.LinAlgError):  # e.g. less than one cycle recorded
        return
    attrs = result.dataset.attrs
    for k, v in metrics.items():
        if v is None:
            continue
        if isinstance(v, dict):  # e.g. wave_speed_ratio_variants: NetCDF attributes are flat
            attrs[f"metric_{k}"] = json.dumps(v)
        else:
            attrs[f"metric_{k}"] = int(v) if isinstance(v, bool) else v
    units = {k: METRIC_UNITS.get(k, "") for k in metrics if metrics[k] is not None}
    attrs["metric_units"] = json.dumps(units)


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
    t_stop: float = 0.0


class _Abort(Exception):
    """Raised inside a solve_ivp right-hand side to stop at an interrupt or the step cap."""

    def __init__(self, status: int, message: str, t: float):
        super().__init__(message)
        self.status, self.message, self.t = status, message, t


def _segment(
    sw: Swimmer, method: str, fun: Callable | None, stim: np.ndarray, t0: float, t1: float, y0: np.ndarray,
    t_eval: np.ndarray, atol: np.ndarray, h_prev: float, signals: _Signals,
) -> _Segment:  # fmt: skip
    """Integrate one segment with a compiled method (dopri5, rkc, rosw) or a solve_ivp method.

    The compiled integrators run in chunks of at most ``_CHUNK_STEPS`` step attempts, resumed
    exactly; between chunks the interrupt flag and the cap ``simulation.max_steps`` are checked.
    """
    from .numerics.integrate import BUDGET, dopri5, fd_jacobian, initial_step, rkc

    sim = sw.config.simulation
    args = sw.kernel_args(stim)
    if method == "rosw":
        return _segment_rosw(sw, fun, stim, t0, t1, y0, t_eval, atol, h_prev, args)
    if method in ("dopri5", "rkc"):
        stepper = dopri5 if method == "dopri5" else rkc
        if h_prev <= 0.0 and method == "dopri5":
            with np.errstate(all="ignore"):
                h_prev = initial_step(fun or sw.rhs_segment(stim), t0, y0, sim.rtol, atol)
        work = np.zeros(y0.size + 2)  # rkc's carried state (fresh per segment, as before)
        t, y, h, n_done, nfev, steps = t0, y0, h_prev, 0, 0, 0
        cols: list[np.ndarray] = []
        h_last = h_prev
        # an rkc step may take up to ~1e4 stages: shorter chunks keep interrupts prompt
        chunk = _CHUNK_STEPS if method == "dopri5" else max(1, _CHUNK_STEPS // 25)
        while True:
            budget = min(chunk, sim.max_steps - steps)
            Y, n_eval, y, t, h_last, h, nf, ns, status = stepper(
                t, t1, y, t_eval[n_done:], sim.rtol, atol, h, sim.max_step, budget, work, args
            )  # fmt: skip
            cols.append(Y[:, :n_eval])
            n_done += n_eval
            nfev += nf
            steps += ns
            if status != BUDGET:
                break
            if steps >= sim.max_steps:
                msg = (
                    f"simulation.max_steps = {sim.max_steps} solver steps used in the segment "
                    f"{t0:.6g} s -> {t1:.6g} s, stopped at t = {t:.6g} s (step {h:.3g} s): "
                    "the problem is too stiff or unstable for these parameters"
                )
                return _Segment(t_eval[:n_done], np.hstack(cols), STEP_CAP, msg, nfev, t_stop=t)
            if signals.signum:
                msg = f"interrupted at t = {t:.6g} s"
                return _Segment(t_eval[:n_done], np.hstack(cols), INTERRUPTED, msg, nfev, t_stop=t)
        Yall = np.hstack(cols)
        if status != 0:
            return _Segment(
                t_eval[:n_done], Yall, -1, f"step size underflow at t = {t:.6g} s", nfev, t_stop=t
            )
        return _Segment(t_eval, Yall, 0, "ok", nfev, h_last=h_last, t_stop=t1)
    from scipy.integrate import solve_ivp  # only for the solve_ivp methods (import cost ~0.5 s)

    inner = fun or sw.rhs_segment(stim)
    max_fev = 12 * sim.max_steps  # solve_ivp hides its step count: bound the evaluations
    count = [0]

    def guarded(t: float, y: np.ndarray) -> np.ndarray:
        count[0] += 1
        if signals.signum:
            raise _Abort(INTERRUPTED, f"interrupted at t = {t:.6g} s", t)
        if count[0] > max_fev:
            msg = (
                f"simulation.max_steps = {sim.max_steps}: more than {max_fev} right-hand-side "
                f"evaluations in the segment {t0:.6g} s -> {t1:.6g} s, stopped at t = {t:.6g} s"
            )
            raise _Abort(STEP_CAP, msg, t)
        return inner(t, y)

    kw: dict[str, Any] = {}
    if (
        method in ("Radau", "BDF", "LSODA")
        and inner.__module__ != "anguilliform.numerics.reference"
    ):
        kw["jac"] = lambda t, y: fd_jacobian(t, y, inner(t, y), args)
    try:
        sol = solve_ivp(guarded, (t0, t1), y0, method=method, t_eval=t_eval, rtol=sim.rtol,
                        atol=atol, max_step=sim.max_step, **kw)  # fmt: skip
    except _Abort as stop:
        empty = np.empty((y0.size, 0))
        return _Segment(t_eval[:0], empty, stop.status, stop.message, count[0], t_stop=t0)
    return _Segment(sol.t, sol.y, sol.status, sol.message, sol.nfev, sol.njev, sol.nlu, t_stop=t1)


def _segment_rosw(
    sw: Swimmer, fun: Callable | None, stim: np.ndarray, t0: float, t1: float, y0: np.ndarray,
    t_eval: np.ndarray, atol: np.ndarray, h_prev: float, args: tuple,
) -> _Segment:  # fmt: skip
    """One segment with the compiled Rosenbrock-W method, in one call capped at
    ``simulation.max_steps`` attempted steps (it has no chunked resume: an interrupt is seen at the
    next segment, i.e. within one activation cycle)."""
    from .numerics.integrate import TOO_MANY_STEPS, initial_step, rosw

    sim = sw.config.simulation
    if h_prev <= 0.0:
        with np.errstate(all="ignore"):
            h_prev = initial_step(fun or sw.rhs_segment(stim), t0, y0, sim.rtol, atol)
    Y, _, h_last, nfev, status, t_fail = rosw(
        t0, t1, y0, t_eval, sim.rtol, atol, h_prev, sim.max_step, args, sim.max_steps
    )
    if status == TOO_MANY_STEPS:
        msg = (
            f"simulation.max_steps = {sim.max_steps} solver steps used in the segment "
            f"{t0:.6g} s -> {t1:.6g} s, stopped at t = {t_fail:.6g} s: the problem is too stiff "
            "or unstable for these parameters"
        )
        n_ok = int(np.searchsorted(t_eval, t_fail, side="right"))
        return _Segment(t_eval[:n_ok], Y[:, :n_ok], STEP_CAP, msg, nfev, t_stop=t_fail)
    if status != 0:
        n_ok = int(np.searchsorted(t_eval, t_fail, side="right"))
        msg = f"step size underflow at t = {t_fail:.6g} s"
        return _Segment(t_eval[:n_ok], Y[:, :n_ok], -1, msg, nfev, t_stop=t_fail)
    return _Segment(t_eval, Y, 0, "ok", nfev, h_last=h_last, t_stop=t1)


def _com(sw: Swimmer, y: np.ndarray) -> np.ndarray:
    x, yy, _, _ = sw.kinematics(y)
    m = sw.mass
    return np.array([np.sum(m * x), np.sum(m * yy)]) / m.sum()


def _diagnose(
    sw: Swimmer, fun: Callable, method: str, t0: float, t1: float, y0: np.ndarray, sol: Any,
    good: np.ndarray, signals: _Signals,
) -> SimulationError:  # fmt: skip
    """Rerun the failed segment recording the first non-finite state or derivative."""
    from scipy.integrate import solve_ivp

    labels = state_labels(sw)
    found: dict[str, Any] = {}
    count = [0]
    # a bounded rerun: with absurd (finite) parameters solve_ivp's Python loop could take hours
    max_fev = min(12 * sw.config.simulation.max_steps, _DIAGNOSIS_FEV)

    def watch(t: float, y: np.ndarray) -> np.ndarray:
        count[0] += 1
        if signals.signum or count[0] > max_fev:  # the diagnosis gives up rather than hang
            raise _Abort(FAILED, "diagnosis stopped", t)
        dy = fun(t, y)
        if not found:
            for name, arr in (("state", y), ("rate of change of", dy)):
                bad = ~np.isfinite(arr)
                if bad.any():
                    found.update(t=t, what=f"{name} {labels[int(np.argmax(bad))]}")
                    break
        return dy

    sim = sw.config.simulation
    try:
        with np.errstate(all="ignore"):
            solve_ivp(watch, (t0, t1), y0, method=method, rtol=sim.rtol, atol=sw.atol_vector(),
                      max_step=sim.max_step)  # fmt: skip
    except _Abort:
        pass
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
        "vx": (("time", "link"), vx, {"units": "m/s", "long_name": "link midpoint x velocity"}),
        "vy": (("time", "link"), vy, {"units": "m/s", "long_name": "link midpoint y velocity"}),
        "omega": (("time", "link"), om, {"units": "rad/s", "long_name": "link angular velocity"}),
        "joint_angle": (
            ("time", "joint"),
            psi,
            {"units": "rad", "long_name": "joint angle phi[j+1] - phi[j]"},
        ),
        "curvature": (("time", "joint"), curv, {"units": "1/m", "long_name": "spline dphi/ds"}),
        "preferred_curvature": (
            ("time", "joint"),
            kappa_pref,
            {"units": "1/m", "long_name": "preferred curvature kappa (spec §8, §9)"},
        ),
        "com_x": (
            ("time",),
            (m * x).sum(1) / m.sum(),
            {"units": "m", "long_name": "centre of mass x"},
        ),
        "com_y": (
            ("time",),
            (m * y).sum(1) / m.sum(),
            {"units": "m", "long_name": "centre of mass y"},
        ),
        "kinetic_energy": (("time",), kinetic, {"units": "J", "long_name": "kinetic energy"}),
        "elastic_energy": (("time",), elastic, {"units": "J", "long_name": "elastic energy"}),
        "momentum_x": (
            ("time",),
            (m * vx).sum(1),
            {"units": "kg m/s", "long_name": "linear momentum x"},
        ),
        "momentum_y": (
            ("time",),
            (m * vy).sum(1),
            {"units": "kg m/s", "long_name": "linear momentum y"},
        ),
        "angular_momentum": (
            ("time",),
            (m * (x * vy - y * vx)).sum(1) + (sw.inertia * om).sum(1),
            {"units": "kg m^2/s", "long_name": "angular momentum about the origin"},
        ),
        "half_width": (
            ("link",),
            sw.b_link,
            {"units": "m", "long_name": "half-width b at link midpoint"},
        ),
        "bending_stiffness": (
            ("joint",),
            sw.EI,
            {"units": "N m^2", "long_name": "bending stiffness EI at joint"},
        ),
        FINAL_STATE: (
            ("state",),
            Y[:, -1],
            {
                "units": "1",
                "long_name": "full state vector at the last sample, SI units per entry "
                "(restart; anguilliform.model.state)",
            },
        ),
    }
    if sw.muscle_driven:
        data.update(_muscle_variables(sw, T, Y, psi, dpsi))
    coords: dict[str, Any] = {
        "time": (
            "time",
            T,
            {"units": "s", "long_name": "simulated time", "standard_name": "time", "axis": "T"},
        ),
        "link": ("link", np.arange(1, n + 1), {"units": "1", "long_name": "link index (1: head)"}),
        "joint": (
            "joint",
            np.arange(1, n),
            {"units": "1", "long_name": "joint index (j joins links j and j+1)"},
        ),
        "s_link": ("link", sw.s_link, {"units": "m", "long_name": "arc length of link midpoint"}),
        "s_joint": ("joint", sw.s_joint, {"units": "m", "long_name": "arc length of joint"}),
        "state": ("state", sw.layout.labels(sw.active), {"long_name": "state vector entry"}),
    }
    if sw.muscle_driven:
        coords["side"] = ("side", ["left", "right"], {"long_name": "body side of the muscle"})
    ds = xr.Dataset(data, coords=coords)
    title = f"anguilliform run {sw.config.name!r}: {sw.config.description or 'custom'}"
    ds.attrs.update(
        {
            **cf_global_attributes(title, "simulate"),
            "config": sw.config.to_toml(),
            "name": sw.config.name,
            "anguilliform_version": __version__,
            "spec": "McMillen, Williams & Holmes (2008), PLoS Comput Biol 4(8): e1000157",
            **attrs,
        }
    )
    return ds


def cf_global_attributes(title: str, what: str) -> dict[str, str]:
    """The CF-1.10 global attributes of every file the package writes (docs/metrics.md)."""
    now = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    return {
        "Conventions": "CF-1.10",
        "title": title,
        "history": f"{now} anguilliform {__version__}: {what}",
        "source": f"anguilliform {__version__}, neuromechanical swimming model",
        "references": "McMillen, Williams & Holmes (2008), PLoS Comput Biol 4(8): e1000157",
    }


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
        "activation": (dims, stim, {"units": "1", "long_name": "stimulus on (1) / off (0)"}),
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
        "has_muscle": (
            ("joint",),
            np.isin(np.arange(nj), act).astype(np.int8),
            {
                "long_name": "joint carries muscles",
                "flag_values": np.array([0, 1], np.int8),
                "flag_meanings": "no_muscle muscle",
            },
        ),
        **_cpg_variables(sw, st, nt, nj),
    }


def _cpg_variables(sw: Swimmer, st: dict[str, np.ndarray], nt: int, nj: int) -> dict[str, Any]:
    if not sw.cpg:
        return {}
    ph = np.zeros((nt, nj))
    ph[:, sw.active] = st["cpg_phase"].T
    sigma = np.zeros((nt, nj))
    sigma[:, sw.active] = st["cpg_strain"].T
    return {
        "cpg_phase": (
            ("time", "joint"),
            ph,
            {"units": "rad", "long_name": "oscillator phase (0 without muscle)"},
        ),
        "cpg_strain": (
            ("time", "joint"),
            sigma,
            {"units": "1", "long_name": "filtered left-side strain fed back to the CPG"},
        ),
    }
