"""The front door of a run: :func:`simulate` plans it (:mod:`.plan`), integrates it (:mod:`.loop`
into a :class:`~.runstate.RunState`) and makes its :class:`~.result.Result` (written to
``output`` if given), raising its error or interrupt; each module it calls calls only lower ones.

The run is cut into segments at every cycle boundary and, for the muscle drive, at every activation
switching time (spec §6), so no integrator steps across a discontinuity of the stimulus. Between
segments and chunks of compiled steps the loop checks the interrupt flag and the step cap; at
every cycle boundary it records the cycle's mean speed (stop='steady').
"""

from __future__ import annotations

import dataclasses
import signal
import time as _time
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Config
from ..model.swimmer import Swimmer
from ..numerics.kernel_cache import drop_stale_kernels
from .coupled_run import refuse_restart_options, simulate_navier_stokes
from .errors import INTERRUPTED, SimulationError, SimulationInterrupted
from .guards import with_method_tolerances
from .loop import integrate
from .plan import make_plan
from .progress import ProgressBar
from .result import Result, make_result
from .runstate import RunState
from .signals import Signals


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
    if config.fluid.enabled and config.fluid.model == "navier_stokes":
        refuse_restart_options(reference, initial is not None, t_start)
        return simulate_navier_stokes(config, output=output, initial_state=initial_state,
                                      handle_signals=handle_signals, initial=initial)  # fmt: skip
    return _simulate(config, progress, output, initial_state, reference, t_start, handle_signals,
                     initial, per_joint=True)  # fmt: skip


def simulate_metrics(config: Config, *, handle_signals: bool = True) -> dict[str, Any]:
    """``simulate(config).metrics()``: the same run and the same metrics (equal values), for a
    caller that keeps only the metrics (a sweep point). Nothing is written, and the per-joint
    arrays of the dataset (``phase_lag``, ``work_per_joint``, ...), which no metric reads, are
    not made. Raises as :func:`simulate` does."""
    if config.fluid.enabled and config.fluid.model == "navier_stokes":
        return simulate(config, handle_signals=handle_signals).metrics()
    result = _simulate(config, False, None, None, False, 0.0, handle_signals, None,
                       per_joint=False)  # fmt: skip
    return result.metrics()


def _simulate(
    config: Config, progress: bool, output: str | Path | None, initial_state: np.ndarray | None,
    reference: bool, t_start: float, handle_signals: bool, initial: Result | None, *,
    per_joint: bool,
) -> Result:  # fmt: skip
    """:func:`simulate` of the compiled and reference drives; ``per_joint``: the dataset gets the
    per-joint analysis (:func:`~.result.make_result`)."""
    drop_stale_kernels()  # before anything compiles: an edited term must not run through a stale rhs
    with Signals(handle_signals) as signals:  # from the start: a signal during setup counts too
        sw = Swimmer.from_config(config)
        plan = make_plan(sw, initial_state, reference, t_start, initial)
        # the method's tolerances where its accuracy level has an entry; the result's configuration
        # holds them (given), so that it reloads to the same run
        tuned = with_method_tolerances(sw, plan.method)
        if tuned is not sw:
            sw, plan = tuned, dataclasses.replace(plan, atol=tuned.atol_vector())
        run = RunState.start(sw, plan, signals)
        wall0 = _time.perf_counter()
        bar = None
        if progress:  # shown only for runs longer than a second of wall time
            fmt = "{task.completed:.2f}/{task.total:.2f} s"
            bar = ProgressBar("simulating", config.simulation.t_end, fmt=fmt, delay=1.0,
                              transient=True)  # fmt: skip
        try:
            integrate(run, reference, bar)
        finally:
            if bar:
                bar.close()
        return _finish(run, sw.config, _time.perf_counter() - wall0, output, per_joint)


def _finish(
    run: RunState, config: Config, wall: float, output: str | Path | None, per_joint: bool
) -> Result:
    """The result of the run (written to ``output`` if given); raises its error or interrupt."""
    T, Y = run.samples()
    signum = run.signals.signum
    if run.status == INTERRUPTED:
        run.error = SimulationError(
            f"interrupted by {signal.Signals(signum).name} at t = {float(T[-1]):.6g} s",
            float(T[-1]), "signal", None,
        )  # fmt: skip
    error = run.error
    result = make_result(run.sw, config, T, Y, run.attributes(wall), complete=error is None,
                         per_joint=per_joint)  # fmt: skip
    if output is not None:
        result.to_netcdf(output)
    if run.status == INTERRUPTED:
        raise SimulationInterrupted(str(error), float(T[-1]), signum, result)
    if error is not None:
        error.partial = result
        raise error
    return result
