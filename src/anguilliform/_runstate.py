"""The bookkeeping of a run while it integrates (:mod:`anguilliform.simulate`): samples so far,
solver statistics, cycle speeds, how it ended; a failed segment's record and the cycle-boundary
check of ``stop = "steady"``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ._guards import Signals, diagnose
from ._segments import Plan, Segment
from .model.swimmer import Swimmer
from .results import FAILED, FINISHED, INTERRUPTED, STEP_CAP, SimulationError


@dataclass
class RunState:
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


def failed(
    sw: Swimmer, plan: Plan, run: RunState, sol: Segment, good: np.ndarray, fun: Callable,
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


def cycle_end(sw: Swimmer, run: RunState, t: float) -> bool:
    """At a cycle boundary t (s), record the cycle's mean speed (m/s); True when stop='steady'
    and the last two cycles' speeds agree within ``simulation.steady_tolerance`` (relative)."""
    sim = sw.config.simulation
    period = 1.0 / sw.config.frequency
    if abs(t / period - round(t / period)) >= 1e-9:  # not a cycle boundary
        return False
    run.com_cycles.append(com(sw, run.y))
    run.speeds.append(float(np.hypot(*(run.com_cycles[-1] - run.com_cycles[-2]))) / period)
    if sim.stop == "steady" and len(run.speeds) >= 3:
        v1, v2 = run.speeds[-2], run.speeds[-1]
        if abs(v2 - v1) <= sim.steady_tolerance * abs(v2):
            run.steady = True
            return True
    return False


def com(sw: Swimmer, y: np.ndarray) -> np.ndarray:
    """Centre of mass (m), shape (2,), of the state y."""
    x, yy, _, _ = sw.kinematics(y)
    m = sw.mass
    return np.array([np.sum(m * x), np.sum(m * yy)]) / m.sum()
