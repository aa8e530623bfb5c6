"""The run of the swimmer: compiled dopri5/rkc/rosw, or a ``scipy.integrate.solve_ivp`` method.

The run is cut into segments at every cycle boundary and, for the muscle drive, at every activation
switching time (spec §6), so no integrator steps across a discontinuity of the stimulus. Between
segments and chunks of compiled steps the driver checks the interrupt flag and the step cap; at
every cycle boundary it records the cycle's mean speed (stop='steady'). The outcome, its dataset
and its file are :mod:`anguilliform.results` (re-exported here).
"""

from __future__ import annotations

import math
import signal
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._guards import Signals, check_initial, diagnose, solver_method
from ._io import ProgressBar
from ._segments import Segment, segment_chunked, segment_rosw, segment_scipy
from .config import Config
from .model.state import FINAL_STATE
from .model.swimmer import Swimmer, state_labels
from .results import (
    FAILED,
    FINISHED,
    INTERRUPTED,
    STEP_CAP,
    Result,
    SimulationError,
    SimulationInterrupted,
    build_dataset,
    cf_global_attributes,
    make_result,
    open_result,
    output_size,
)

__all__ = [
    "FAILED",
    "FINAL_STATE",
    "FINISHED",
    "INTERRUPTED",
    "STEP_CAP",
    "Result",
    "SimulationError",
    "SimulationInterrupted",
    "build_dataset",
    "cf_global_attributes",
    "open_result",
    "output_size",
    "simulate",
    "state_labels",
]

# step attempts per call of the compiled integrators: the interrupt flag is checked between calls
# (a resumed call continues the same step sequence, so chunking does not change results)
_CHUNK_STEPS = 500

_COMPILED = ("dopri5", "rkc", "rosw")  # the compiled integrators of ``numerics.integrate``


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
        State vector, layout of :class:`anguilliform.model.state.StateLayout` (default: straight, at rest).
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
    with Signals(handle_signals) as signals:  # from the start: a signal during setup counts too
        return _run(config, progress, output, initial_state, reference, t_start, signals, initial)


@dataclass
class _Plan:
    """What a run integrates: the segments [starts[i], breaks[i]] (s) and their stimuli
    (n_segments, n_act), the output grid t_out (s), the start and the solver."""

    t_start: float
    y0: np.ndarray  # (n_state,) initial state
    h_prev: float  # the last step (s) of the run restarted from; 0: choose one
    prior_speeds: list[float]  # cycle speeds (m/s) of the run restarted from
    t_out: np.ndarray
    starts: np.ndarray
    breaks: np.ndarray
    stims: np.ndarray
    atol: np.ndarray  # (n_state,)
    method: str
    diag_method: str  # the solve_ivp method of a failure's diagnosis


@dataclass
class _RunState:
    """The integration so far: samples, solver statistics, cycle speeds and how it ended."""

    t0: float  # start of the next segment (s)
    y: np.ndarray  # state at t0
    h_prev: float  # last step (s)
    speeds: list[float]  # mean speed of every finished cycle (m/s)
    com_cycles: list[np.ndarray]  # centre of mass at every cycle boundary (m)
    ts: list[np.ndarray] = field(default_factory=list)
    ys: list[np.ndarray] = field(default_factory=list)
    stats: dict[str, int] = field(
        default_factory=lambda: {"nfev": 0, "njev": 0, "nlu": 0, "segments": 0}
    )
    steady: bool = False
    status: int = FINISHED
    error: SimulationError | None = None


def _segment_breaks(sw: Swimmer, t_end: float, t_start: float = 0.0) -> np.ndarray:
    """Segment ends (s) in (t_start, t_end]: cycle boundaries and prescribed switching times."""
    period = 1.0 / sw.config.frequency
    cycles = period * np.arange(1, int(math.floor(t_end / period + 1e-9)) + 1)
    pts = [cycles]
    if sw.n_act and not sw.cpg:  # the CPG's switches are state-dependent: found by step control
        pts.append(sw.activation.switch_times(t_end))
    t = np.unique(np.concatenate([*pts, [t_end]]))
    t = t[(t > t_start + 1e-12) & (t <= t_end)]
    keep = np.concatenate([np.diff(t) > 1e-9, [True]])  # drop near-duplicates, keep t_end
    return t[keep]


def _run(
    config: Config, progress: bool, output: str | Path | None, initial_state: np.ndarray | None,
    reference: bool, t_start: float, signals: Signals, initial: Result | None = None,
) -> Result:  # fmt: skip
    """:func:`simulate` with its signal flag: plan, integrate, assemble the result."""
    sw = Swimmer.from_config(config)
    plan = _plan(sw, initial_state, reference, t_start, initial)
    run = _RunState(
        plan.t_start, plan.y0, plan.h_prev, list(plan.prior_speeds), [_com(sw, plan.y0)]
    )
    run.ts.append(np.array([plan.t_start]))
    run.ys.append(plan.y0[:, None])
    wall0 = _time.perf_counter()
    bar = None
    if progress:  # shown only for runs longer than a second of wall time
        fmt = "{task.completed:.2f}/{task.total:.2f} s"
        bar = ProgressBar("simulating", config.simulation.t_end, fmt=fmt, delay=1.0, transient=True)
    try:
        _integrate(sw, plan, run, reference, signals, bar)
    finally:
        if bar:
            bar.close()
    return _finish(sw, config, plan, run, _time.perf_counter() - wall0, output, signals)


def _plan(
    sw: Swimmer, initial_state: np.ndarray | None, reference: bool, t_start: float,
    initial: Result | None,
) -> _Plan:  # fmt: skip
    """The segments, output grid and solver of a run from ``initial_state`` or ``initial``."""
    sim = sw.config.simulation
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
    check_initial(sw, t_start, y, sw.rhs_segment(stims[0]))
    atol = sw.atol_vector()
    method = solver_method(sw, t_start)
    if reference and method in _COMPILED:
        method = "DOP853"
    diag_method = "RK45" if method in _COMPILED else method
    return _Plan(t_start, y, h_prev, prior_speeds, t_out, starts, breaks, stims, atol, method,
                 diag_method)  # fmt: skip


def _integrate(
    sw: Swimmer, plan: _Plan, run: _RunState, reference: bool, signals: Signals,
    bar: ProgressBar | None,
) -> None:  # fmt: skip
    """Integrate the segments in order into ``run`` until the end, a failure, an interrupt or
    the steady state."""
    if reference:  # the numpy oracle: imported only for verification runs
        from .numerics.reference import reference_rhs
    t_out = plan.t_out
    lo = np.searchsorted(t_out, plan.starts + 1e-12, side="right")
    hi = np.searchsorted(t_out, plan.breaks - 1e-12, side="left")
    for i_seg, t1 in enumerate(plan.breaks):
        if signals.signum:  # between segments (and before the first)
            run.status = INTERRUPTED
            return
        stim = plan.stims[i_seg]
        fun = reference_rhs(sw, stim) if reference else None
        inside = t_out[lo[i_seg] : hi[i_seg]]
        t_eval = np.append(inside, t1)
        sol = _segment(sw, plan.method, fun, stim, run.t0, t1, run.y, t_eval, plan.atol,
                       run.h_prev, signals)  # fmt: skip
        run.h_prev = sol.h_last
        for k, n in (("nfev", sol.nfev), ("njev", sol.njev), ("nlu", sol.nlu), ("segments", 1)):
            run.stats[k] += n
        good = np.isfinite(sol.y).all(axis=0)
        if sol.status < 0 or not good.all() or sol.t.size != t_eval.size:
            _failed(sw, plan, run, sol, good, fun or sw.rhs_segment(stim), t1, inside.size, signals)
            return
        run.y = sol.y[:, -1].copy()
        k = np.searchsorted(t_out, t1)
        n_keep = inside.size + int(k < t_out.size and abs(t_out[k] - t1) < 1e-9)
        run.ts.append(sol.t[:n_keep])
        run.ys.append(sol.y[:, :n_keep])
        if bar:
            bar.update(completed=float(t1))
        run.t0 = float(t1)
        if _cycle_end(sw, run, t1):
            return


def _failed(
    sw: Swimmer, plan: _Plan, run: _RunState, sol: Segment, good: np.ndarray, fun: Callable,
    t1: float, n_inside: int, signals: Signals,
) -> None:  # fmt: skip
    """Record a failed segment run.t0 -> t1: its error (diagnosed when not a step cap or an
    interrupt) and its good samples on the output grid (t1 is stored only if on the grid)."""
    if sol.status in (STEP_CAP, INTERRUPTED):
        run.status = sol.status
        run.error = SimulationError(sol.message, float(sol.t_stop), "solver steps", None)
    else:
        run.status = FAILED
        run.error = diagnose(sw, fun, plan.diag_method, run.t0, t1, run.y, sol, good, signals)
        if signals.signum:  # the signal came while diagnosing: it is an interrupt
            run.status = INTERRUPTED
    n_ok = int(np.argmin(good)) if not good.all() else sol.t.size
    n_ok = min(n_ok, n_inside)
    run.ts.append(sol.t[:n_ok])
    run.ys.append(sol.y[:, :n_ok])


def _cycle_end(sw: Swimmer, run: _RunState, t: float) -> bool:
    """At a cycle boundary t (s), record the cycle's mean speed (m/s); True when stop='steady'
    and the last two cycles' speeds agree within ``simulation.steady_tolerance`` (relative)."""
    sim = sw.config.simulation
    period = 1.0 / sw.config.frequency
    if abs(t / period - round(t / period)) >= 1e-9:  # not a cycle boundary
        return False
    run.com_cycles.append(_com(sw, run.y))
    run.speeds.append(float(np.hypot(*(run.com_cycles[-1] - run.com_cycles[-2]))) / period)
    if sim.stop == "steady" and len(run.speeds) >= 3:
        v1, v2 = run.speeds[-2], run.speeds[-1]
        if abs(v2 - v1) <= sim.steady_tolerance * abs(v2):
            run.steady = True
            return True
    return False


def _finish(
    sw: Swimmer, config: Config, plan: _Plan, run: _RunState, wall: float,
    output: str | Path | None, signals: Signals,
) -> Result:  # fmt: skip
    """The result of the run (written to ``output`` if given); raises its error or interrupt."""
    T = np.concatenate(run.ts)
    Y = np.concatenate(run.ys, axis=1)
    if run.status == INTERRUPTED:
        run.error = SimulationError(
            f"interrupted by {signal.Signals(signals.signum).name} at t = {float(T[-1]):.6g} s",
            float(T[-1]), "signal", None,
        )  # fmt: skip
    error = run.error
    attrs = {
        "status": run.status,
        "message": str(error) if error else "simulation finished",
        "method": plan.method,
        "nfev": run.stats["nfev"],
        "njev": run.stats["njev"],
        "nlu": run.stats["nlu"],
        "n_segments": run.stats["segments"],
        "wall_time_s": wall,
        "steady_reached": int(run.steady),
        "cycle_speeds_m_per_s": np.asarray(run.speeds, dtype=float),
        "last_step_s": float(run.h_prev),
        "t_start_s": float(plan.t_start),
    }
    result = make_result(sw, config, T, Y, attrs, complete=error is None)
    if output is not None:
        result.to_netcdf(output)
    if run.status == INTERRUPTED:
        raise SimulationInterrupted(str(error), float(T[-1]), signals.signum, result)
    if error is not None:
        error.partial = result
        raise error
    return result


def _com(sw: Swimmer, y: np.ndarray) -> np.ndarray:
    """Centre of mass (m), shape (2,), of the state y."""
    x, yy, _, _ = sw.kinematics(y)
    m = sw.mass
    return np.array([np.sum(m * x), np.sum(m * yy)]) / m.sum()


def _segment(
    sw: Swimmer, method: str, fun: Callable | None, stim: np.ndarray, t0: float, t1: float, y0: np.ndarray,
    t_eval: np.ndarray, atol: np.ndarray, h_prev: float, signals: Signals,
) -> Segment:  # fmt: skip
    """Integrate one segment with a compiled method (dopri5, rkc, rosw) or a solve_ivp method."""
    args = sw.kernel_args(stim)
    if method == "rosw":
        return segment_rosw(sw, fun, stim, t0, t1, y0, t_eval, atol, h_prev, args)
    if method in ("dopri5", "rkc"):
        return segment_chunked(sw, method, fun, stim, t0, t1, y0, t_eval, atol, h_prev, signals,
                               args, _CHUNK_STEPS)  # fmt: skip
    return segment_scipy(sw, method, fun, stim, t0, t1, y0, t_eval, atol, signals, args)
