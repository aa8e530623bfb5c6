"""The plan of a run and its segments (no stimulus switch inside one): the segments, their
stimuli, output times and solver (:func:`make_plan`), and one segment integrated by each family
of methods: the compiled dopri5 and rkc in resumable chunks,
the compiled Rosenbrock-W and IMEX methods in one capped call, and the solve_ivp methods with a guarded right-hand
side. Every path stops at ``simulation.max_steps`` and (except rosw and ark4) at the interrupt flag,
returning the samples reached. (dopri5 and ark4 without the numpy reference run many segments per
compiled call: :mod:`anguilliform._batched`, with the layout of :class:`EvalLayout`.)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._guards import Abort, Signals, check_initial, solver_method
from .model.swimmer import Swimmer
from .numerics.status import Status
from .results import FAILED, FINISHED, INTERRUPTED, STEP_CAP, Result

_COMPILED = ("dopri5", "rkc", "rosw", "ark4")  # the compiled integrators of ``numerics.integrate``


# the run status (``results``) of a segment whose integrator call ended with a numerics Status
_RESULT_STATUS = {
    Status.OK: FINISHED,
    Status.BAD_SAMPLE: FINISHED,  # the samples are kept; the non-finite one ends the run
    Status.NON_FINITE: FAILED,
    Status.STEP_TOO_SMALL: FAILED,
    Status.TOO_MANY_STEPS: STEP_CAP,
}


def result_status(status: int, capped: bool = False) -> int:
    """The run status of a segment whose compiled call ended with ``status`` (a
    :class:`~anguilliform.numerics.status.Status`): BUDGET is the step cap if ``capped`` (the
    segment used ``simulation.max_steps``), else an interrupt; the one map of the two."""
    if status == Status.BUDGET:
        return STEP_CAP if capped else INTERRUPTED
    return _RESULT_STATUS[Status(status)]


@dataclass
class Segment:
    """Samples t (n,) s and y (n_state, n) of a segment, its run status (``results``: FINISHED,
    or a failure's; see :func:`result_status`), message, solver counts, last step h_last (s)
    and the time t_stop (s) it reached."""

    t: np.ndarray
    y: np.ndarray
    status: int
    message: str
    nfev: int
    njev: int = 0
    nlu: int = 0
    h_last: float = 0.0
    t_stop: float = 0.0


@dataclass
class Plan:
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


def make_plan(
    sw: Swimmer, initial_state: np.ndarray | None, reference: bool, t_start: float,
    initial: Result | None,
) -> Plan:  # fmt: skip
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
    breaks = segment_breaks(sw, t_end, t_start)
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
    return Plan(t_start, y, h_prev, prior_speeds, t_out, starts, breaks, stims, atol, method,
                 diag_method)  # fmt: skip


def segment_breaks(sw: Swimmer, t_end: float, t_start: float = 0.0) -> np.ndarray:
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


@dataclass
class EvalLayout:
    """The output times of all segments in one array: segment i's are
    ``t[off[i] : off[i + 1]]``, the grid times strictly inside it and then its end breaks[i];
    ``keep`` (len(t),) marks the samples the result stores (the end only if on the grid);
    ``stop[i]`` is one past the first cycle boundary at or after segment i (or the number of
    segments): where a compiled batch of segments ends, so the cycle's speed can be recorded."""

    t: np.ndarray
    off: np.ndarray
    keep: np.ndarray
    stop: np.ndarray


def eval_layout(
    t_out: np.ndarray, starts: np.ndarray, breaks: np.ndarray, period: float
) -> EvalLayout:
    """The :class:`EvalLayout` of segments [starts[i], breaks[i]] (s) on the output grid t_out (s),
    with the cycle boundaries at the multiples of ``period`` (s)."""
    lo = np.searchsorted(t_out, starts + 1e-12, side="right")
    hi = np.searchsorted(t_out, breaks - 1e-12, side="left")
    k = np.searchsorted(t_out, breaks)
    on_grid = np.zeros(breaks.size, dtype=bool)
    inside_k = k < t_out.size
    on_grid[inside_k] = np.abs(t_out[k[inside_k]] - breaks[inside_k]) < 1e-9
    ts, keep = [], []
    for i in range(breaks.size):
        ts.append(t_out[lo[i] : hi[i]])
        ts.append(breaks[i : i + 1])
        keep.append(np.ones(hi[i] - lo[i] + 1, dtype=bool))
        keep[-1][-1] = on_grid[i]
    off = np.concatenate([[0], np.cumsum(hi - lo + 1)])
    cycle = np.flatnonzero(np.abs(breaks / period - np.round(breaks / period)) < 1e-9)
    nxt = np.searchsorted(cycle, np.arange(breaks.size))
    stop = np.where(nxt < cycle.size, cycle[np.minimum(nxt, cycle.size - 1)] + 1, breaks.size)
    return EvalLayout(np.concatenate(ts), off, np.concatenate(keep), stop)


def segment_chunked(
    sw: Swimmer, method: str, fun: Callable | None, stim: np.ndarray, t0: float, t1: float,
    y0: np.ndarray, t_eval: np.ndarray, atol: np.ndarray, h_prev: float, signals: Signals,
    args: tuple, chunk_steps: int,
) -> Segment:  # fmt: skip
    """One segment with dopri5 or rkc, in chunks of at most ``chunk_steps`` step attempts,
    resumed exactly; between chunks the interrupt flag and ``simulation.max_steps`` are checked."""
    from .numerics.integrate import Options, dopri5, initial_step, rkc

    sim = sw.config.simulation
    stepper = dopri5 if method == "dopri5" else rkc
    if h_prev <= 0.0 and method == "dopri5":
        with np.errstate(all="ignore"):
            h_prev = initial_step(fun or sw.rhs_segment(stim), t0, y0, sim.rtol, atol)
    work = np.zeros(y0.size + 2)  # rkc's carried state (fresh per segment, as before)
    t, y, h, n_done, nfev, steps = t0, y0, h_prev, 0, 0, 0
    cols: list[np.ndarray] = []
    h_last = h_prev
    # an rkc step may take up to ~1e4 stages: shorter chunks keep interrupts prompt
    chunk = chunk_steps if method == "dopri5" else max(1, chunk_steps // 25)
    while True:
        budget = min(chunk, sim.max_steps - steps)
        out = stepper(t, t1, y, t_eval[n_done:], Options(sim.rtol, atol, h, sim.max_step, budget),
                      work, args)  # fmt: skip
        y, t, h_last, h = out.y, out.t, out.h_last, out.h_next
        cols.append(out.Y[:, : out.n_eval])
        n_done += out.n_eval
        nfev += out.nfev
        steps += out.n_steps
        if out.status != Status.BUDGET:
            break
        if steps >= sim.max_steps:
            msg = (
                f"simulation.max_steps = {sim.max_steps} solver steps used in the segment "
                f"{t0:.6g} s -> {t1:.6g} s, stopped at t = {t:.6g} s (step {h:.3g} s): "
                "the problem is too stiff or unstable for these parameters"
            )
            code = result_status(out.status, capped=True)
            return Segment(t_eval[:n_done], np.hstack(cols), code, msg, nfev, t_stop=t)
        if signals.signum:
            msg = f"interrupted at t = {t:.6g} s"
            code = result_status(out.status)
            return Segment(t_eval[:n_done], np.hstack(cols), code, msg, nfev, t_stop=t)
    Yall = np.hstack(cols)
    if out.status != Status.OK:
        msg = f"step size underflow at t = {t:.6g} s"
        return Segment(t_eval[:n_done], Yall, result_status(out.status), msg, nfev, t_stop=t)
    return Segment(t_eval, Yall, FINISHED, "ok", nfev, h_last=h_last, t_stop=t1)


def segment_scipy(
    sw: Swimmer, method: str, fun: Callable | None, stim: np.ndarray, t0: float, t1: float,
    y0: np.ndarray, t_eval: np.ndarray, atol: np.ndarray, signals: Signals, args: tuple,
) -> Segment:  # fmt: skip
    """One segment with a solve_ivp method; its right-hand side stops the solver at an interrupt
    or after 12 ``simulation.max_steps`` evaluations (solve_ivp hides its step count)."""
    from scipy.integrate import solve_ivp  # only for the solve_ivp methods (import cost ~0.5 s)

    from .numerics.integrate import fd_jacobian

    sim = sw.config.simulation
    inner = fun or sw.rhs_segment(stim)
    max_fev = 12 * sim.max_steps
    count = [0]

    def guarded(t: float, y: np.ndarray) -> np.ndarray:
        count[0] += 1
        if signals.signum:
            raise Abort(INTERRUPTED, f"interrupted at t = {t:.6g} s", t)
        if count[0] > max_fev:
            msg = (
                f"simulation.max_steps = {sim.max_steps}: more than {max_fev} right-hand-side "
                f"evaluations in the segment {t0:.6g} s -> {t1:.6g} s, stopped at t = {t:.6g} s"
            )
            raise Abort(STEP_CAP, msg, t)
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
    except Abort as stop:
        empty = np.empty((y0.size, 0))
        return Segment(t_eval[:0], empty, stop.status, stop.message, count[0], t_stop=t0)
    return Segment(sol.t, sol.y, sol.status, sol.message, sol.nfev, sol.njev, sol.nlu, t_stop=t1)


def segment_implicit(
    sw: Swimmer, method: str, fun: Callable | None, stim: np.ndarray, t0: float, t1: float,
    y0: np.ndarray, t_eval: np.ndarray, atol: np.ndarray, h_prev: float, args: tuple,
) -> Segment:  # fmt: skip
    """One segment with a compiled linearly implicit method (the Rosenbrock-W 'rosw' or the IMEX
    'ark4'), in one call capped at ``simulation.max_steps`` attempted steps (no chunked resume: an
    interrupt is seen at the next segment, i.e. within one activation cycle)."""
    from .numerics.integrate import Options, ark4, initial_step, rosw

    sim = sw.config.simulation
    if h_prev <= 0.0:
        with np.errstate(all="ignore"):
            h_prev = initial_step(fun or sw.rhs_segment(stim), t0, y0, sim.rtol, atol)
    stepper = ark4 if method == "ark4" else rosw
    opts = Options(sim.rtol, atol, h_prev, sim.max_step, sim.max_steps)
    out = stepper(t0, t1, y0, t_eval, opts, np.zeros(0), args)
    return implicit_segment(sw, out.status, out.Y, t0, t1, t_eval, out.nfev, out.h_last, out.t)


def implicit_segment(
    sw: Swimmer, status: int, Y: np.ndarray, t0: float, t1: float, t_eval: np.ndarray, nfev: int,
    h_last: float, t_fail: float,
) -> Segment:  # fmt: skip
    """The :class:`Segment` of one rosw or ark4 call t0 -> t1 (s) that returned ``status``, the
    samples Y at t_eval, and, when it failed, the time t_fail (s) it stopped at."""
    sim = sw.config.simulation
    if status == Status.TOO_MANY_STEPS:
        msg = (
            f"simulation.max_steps = {sim.max_steps} solver steps used in the segment "
            f"{t0:.6g} s -> {t1:.6g} s, stopped at t = {t_fail:.6g} s: the problem is too stiff "
            "or unstable for these parameters"
        )
        n_ok = int(np.searchsorted(t_eval, t_fail, side="right"))
        return Segment(t_eval[:n_ok], Y[:, :n_ok], result_status(status), msg, nfev, t_stop=t_fail)
    if status not in (Status.OK, Status.BAD_SAMPLE):
        n_ok = int(np.searchsorted(t_eval, t_fail, side="right"))
        msg = f"step size underflow at t = {t_fail:.6g} s"
        return Segment(t_eval[:n_ok], Y[:, :n_ok], result_status(status), msg, nfev, t_stop=t_fail)
    return Segment(t_eval, Y, FINISHED, "ok", nfev, h_last=h_last, t_stop=t1)


def integrate_segment(
    sw: Swimmer, method: str, fun: Callable | None, stim: np.ndarray, t0: float, t1: float,
    y0: np.ndarray, t_eval: np.ndarray, atol: np.ndarray, h_prev: float, signals: Signals,
    chunk_steps: int,
) -> Segment:  # fmt: skip
    """Integrate one segment with a compiled method (dopri5, rkc, rosw, ark4) or a solve_ivp method."""
    args = sw.kernel_args(stim)
    if method in ("rosw", "ark4"):
        return segment_implicit(sw, method, fun, stim, t0, t1, y0, t_eval, atol, h_prev, args)
    if method in ("dopri5", "rkc"):
        return segment_chunked(sw, method, fun, stim, t0, t1, y0, t_eval, atol, h_prev, signals,
                               args, chunk_steps)  # fmt: skip
    return segment_scipy(sw, method, fun, stim, t0, t1, y0, t_eval, atol, signals, args)
