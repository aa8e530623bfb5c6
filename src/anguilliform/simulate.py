"""The run of the swimmer: compiled dopri5/rkc/rosw, or a ``scipy.integrate.solve_ivp`` method.

The run is cut into segments at every cycle boundary and, for the muscle drive, at every activation
switching time (spec §6), so no integrator steps across a discontinuity of the stimulus. Between
segments and chunks of compiled steps the driver checks the interrupt flag and the step cap; at
every cycle boundary it records the cycle's mean speed (stop='steady'). The outcome, its dataset
and its file are :mod:`anguilliform.results` (re-exported here).
"""

from __future__ import annotations

import signal
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._guards import Signals, diagnose
from ._io import ProgressBar
from ._segments import EvalLayout, Plan, Segment, eval_layout, integrate_segment, make_plan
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

# the methods whose segments run in compiled batches (numerics/drive.py); the others (and the numpy
# reference) one segment per call: a test empties it to compare the two paths bit for bit
_BATCHED = ("dopri5",)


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


def _run(
    config: Config, progress: bool, output: str | Path | None, initial_state: np.ndarray | None,
    reference: bool, t_start: float, signals: Signals, initial: Result | None = None,
) -> Result:  # fmt: skip
    """:func:`simulate` with its signal flag: plan, integrate, assemble the result."""
    sw = Swimmer.from_config(config)
    plan = make_plan(sw, initial_state, reference, t_start, initial)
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


def _integrate(
    sw: Swimmer, plan: Plan, run: _RunState, reference: bool, signals: Signals,
    bar: ProgressBar | None,
) -> None:  # fmt: skip
    """Integrate the segments in order into ``run`` until the end, a failure, an interrupt or
    the steady state."""
    if plan.method in _BATCHED and not reference:
        _integrate_batched(sw, plan, run, signals, bar)
        return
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
        sol = integrate_segment(sw, plan.method, fun, stim, run.t0, t1, run.y, t_eval, plan.atol,
                                run.h_prev, signals, _CHUNK_STEPS)  # fmt: skip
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


def _integrate_batched(
    sw: Swimmer, plan: Plan, run: _RunState, signals: Signals, bar: ProgressBar | None
) -> None:
    """:func:`_integrate` for dopri5: the segments up to each cycle boundary in compiled calls
    (``numerics.drive.dopri5_segments``: the same dopri5 calls as the per-segment loop, so the
    same results), back in Python every ``_CHUNK_STEPS`` step attempts for the interrupt flag
    and the step cap, and at every cycle boundary for its speed (stop='steady')."""
    from .numerics.drive import dopri5_segments
    from .numerics.integrate import BUDGET, OK, initial_step

    sim = sw.config.simulation
    lay = eval_layout(plan.t_out, plan.starts, plan.breaks, 1.0 / sw.config.frequency)
    p = sw.kernel_args(plan.stims[0])  # its stimulus is overwritten segment by segment
    h = run.h_prev
    if h <= 0.0:
        with np.errstate(all="ignore"):
            h = initial_step(sw.rhs_segment(plan.stims[0]), run.t0, run.y, sim.rtol, plan.atol)
    i, t, y, steps, n_done = 0, run.t0, run.y, 0, 0
    while i < plan.breaks.size:
        i_stop, base = int(lay.stop[i]), int(lay.off[i])
        Y_out = np.empty((run.y.size, int(lay.off[i_stop]) - base))
        while i < i_stop:
            if steps == 0 and signals.signum:  # between segments (and before the first)
                run.status = INTERRUPTED
                return
            i_new, t, y, h, steps, n_done, nfev, status = dopri5_segments(
                i, i_stop, plan.breaks, plan.stims, lay.t, lay.off, base, t, y, h, steps, n_done,
                sim.rtol, plan.atol, sim.max_step, sim.max_steps, _CHUNK_STEPS, Y_out, p,
            )  # fmt: skip
            run.stats["nfev"] += nfev
            _record_batch(run, plan, lay, Y_out, base, i, i_new, bar)
            i = i_new
            if status == OK:
                run.h_prev = h
            elif status != BUDGET or steps >= sim.max_steps or signals.signum:
                _batch_failed(sw, plan, run, lay, Y_out[:, int(lay.off[i]) - base :], i, t, h,
                              steps, n_done, status, signals)  # fmt: skip
                return
        if _cycle_end(sw, run, float(plan.breaks[i - 1])):
            return


def _record_batch(
    run: _RunState, plan: Plan, lay: EvalLayout, Y_out: np.ndarray, base: int, i0: int, i1: int,
    bar: ProgressBar | None,
) -> None:  # fmt: skip
    """Store the finished segments i0 .. i1-1 of a compiled batch (their samples on the output
    grid, their count, the state and time at the end of the last)."""
    if i1 == i0:
        return
    a, b = int(lay.off[i0]), int(lay.off[i1])
    keep = lay.keep[a:b]
    run.ts.append(lay.t[a:b][keep])
    # C order, as the per-segment loop's samples: the dataset's sums over links (centre of mass,
    # energies) then add in the same order, bit for bit (a boolean column index gives F order)
    run.ys.append(np.ascontiguousarray(Y_out[:, a - base : b - base][:, keep]))
    run.stats["segments"] += i1 - i0
    run.y = Y_out[:, b - 1 - base].copy()
    run.t0 = float(plan.breaks[i1 - 1])
    if bar:
        bar.update(completed=run.t0)


def _batch_failed(
    sw: Swimmer, plan: Plan, run: _RunState, lay: EvalLayout, Y: np.ndarray, i: int, t: float,
    h: float, steps: int, n_done: int, status: int, signals: Signals,
) -> None:  # fmt: skip
    """Record segment i of a compiled batch, stopped at t (s) with step h (s) after ``steps``
    attempts and ``n_done`` samples (the first columns of Y): the step cap or an interrupt
    (status BUDGET), a step-size underflow or a non-finite sample (BAD_SAMPLE); the same
    records as the per-segment loop's."""
    from .numerics.drive import BAD_SAMPLE
    from .numerics.integrate import BUDGET

    sim = sw.config.simulation
    t_eval = lay.t[int(lay.off[i]) : int(lay.off[i + 1])]
    t0, t1 = float(plan.starts[i]), float(plan.breaks[i])
    Y = Y[:, :n_done]
    if status == BAD_SAMPLE:
        seg = Segment(t_eval, Y, 0, "ok", 0, h_last=h, t_stop=t1)
    elif status == BUDGET and steps >= sim.max_steps:
        msg = (
            f"simulation.max_steps = {sim.max_steps} solver steps used in the segment "
            f"{t0:.6g} s -> {t1:.6g} s, stopped at t = {t:.6g} s (step {h:.3g} s): "
            "the problem is too stiff or unstable for these parameters"
        )
        seg = Segment(t_eval[:n_done], Y, STEP_CAP, msg, 0, t_stop=t)
    elif status == BUDGET:
        seg = Segment(t_eval[:n_done], Y, INTERRUPTED, f"interrupted at t = {t:.6g} s", 0, t_stop=t)
    else:
        seg = Segment(t_eval[:n_done], Y, -1, f"step size underflow at t = {t:.6g} s", 0, t_stop=t)
    run.h_prev = seg.h_last
    run.stats["segments"] += 1
    good = np.isfinite(seg.y).all(axis=0)
    _failed(sw, plan, run, seg, good, sw.rhs_segment(plan.stims[i]), t1, t_eval.size - 1, signals)


def _failed(
    sw: Swimmer, plan: Plan, run: _RunState, sol: Segment, good: np.ndarray, fun: Callable,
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
    sw: Swimmer, config: Config, plan: Plan, run: _RunState, wall: float,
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
        "last_step_s": float(run.h_prev),  # the step a continuation starts with (s)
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
