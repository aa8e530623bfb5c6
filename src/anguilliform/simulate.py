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
from pathlib import Path

import numpy as np

from ._batched import integrate_ark4_batched, integrate_dopri5_batched
from ._guards import Signals
from ._io import ProgressBar
from ._runstate import RunState, com, cycle_end, failed
from ._segments import Plan, integrate_segment, make_plan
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
_BATCHED = ("dopri5", "ark4")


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


def _run(
    config: Config, progress: bool, output: str | Path | None, initial_state: np.ndarray | None,
    reference: bool, t_start: float, signals: Signals, initial: Result | None = None,
) -> Result:  # fmt: skip
    """:func:`simulate` with its signal flag: plan, integrate, assemble the result."""
    sw = Swimmer.from_config(config)
    plan = make_plan(sw, initial_state, reference, t_start, initial)
    run = RunState(plan.t_start, plan.y0, plan.h_prev, list(plan.prior_speeds), [com(sw, plan.y0)])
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
    sw: Swimmer, plan: Plan, run: RunState, reference: bool, signals: Signals,
    bar: ProgressBar | None,
) -> None:  # fmt: skip
    """Integrate the segments in order into ``run`` until the end, a failure, an interrupt or
    the steady state."""
    if plan.method in _BATCHED and not reference:
        if plan.method == "ark4":
            integrate_ark4_batched(sw, plan, run, signals, bar, _CHUNK_STEPS)
        else:
            integrate_dopri5_batched(sw, plan, run, signals, bar, _CHUNK_STEPS)
        return
    _integrate_segments(sw, plan, run, reference, signals, bar)


def _integrate_segments(
    sw: Swimmer, plan: Plan, run: RunState, reference: bool, signals: Signals,
    bar: ProgressBar | None,
) -> None:  # fmt: skip
    """:func:`_integrate` one segment per call (rosw, rkc, the solve_ivp methods, the reference)."""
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
        for key, n in (("nfev", sol.nfev), ("njev", sol.njev), ("nlu", sol.nlu), ("segments", 1)):
            run.stats[key] += n
        good = np.isfinite(sol.y).all(axis=0)
        if sol.status < 0 or not good.all() or sol.t.size != t_eval.size:
            failed(sw, plan, run, sol, good, fun or sw.rhs_segment(stim), t1, inside.size, signals)
            return
        run.y = sol.y[:, -1].copy()
        k = np.searchsorted(t_out, t1)
        n_keep = inside.size + int(k < t_out.size and abs(t_out[k] - t1) < 1e-9)
        run.ts.append(sol.t[:n_keep])
        run.ys.append(sol.y[:, :n_keep])
        if bar:
            bar.update(completed=float(t1))
        run.t0 = float(t1)
        if cycle_end(sw, run, t1):
            return


def _finish(
    sw: Swimmer, config: Config, plan: Plan, run: RunState, wall: float,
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
