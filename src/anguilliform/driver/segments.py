"""One segment of a run integrated by each family of methods: the compiled dopri5 and rkc in
resumable chunks, the compiled Rosenbrock-W and IMEX methods in one capped call, and the solve_ivp
methods with a guarded right-hand side. Every path stops at ``simulation.max_steps`` and (except
rosw and ark4) at the interrupt flag, returning the samples reached as a :class:`Segment`.
(dopri5 and ark4 without the numpy reference run many segments per compiled call:
:mod:`.batched`.)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..model.swimmer import Swimmer
from ..numerics.status import Status
from .errors import FINISHED, INTERRUPTED, STEP_CAP, result_status
from .guards import Abort

if TYPE_CHECKING:
    from .signals import Signals


@dataclass
class Segment:
    """Samples t (n,) s and y (n_state, n) of a segment, its run status (:mod:`.errors`: FINISHED,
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


def segment_chunked(
    sw: Swimmer, method: str, fun: Callable | None, stim: np.ndarray, t0: float, t1: float,
    y0: np.ndarray, t_eval: np.ndarray, atol: np.ndarray, h_prev: float, signals: Signals,
    args: tuple, chunk_steps: int,
) -> Segment:  # fmt: skip
    """One segment with dopri5 or rkc, in chunks of at most ``chunk_steps`` step attempts,
    resumed exactly; between chunks the interrupt flag and ``simulation.max_steps`` are checked."""
    from ..numerics.integrate import Options, dopri5, initial_step, rkc

    sim = sw.config.simulation
    stepper = dopri5 if method == "dopri5" else rkc
    if h_prev <= 0.0 and method == "dopri5":
        with np.errstate(all="ignore"):
            h_prev = initial_step(fun or sw.rhs_segment(stim), t0, y0, sim.rtol, atol)
    work = np.zeros(y0.size + 2)  # rkc's carried state (fresh per segment)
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

    from ..numerics.integrate import fd_jacobian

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
    from ..numerics.integrate import Options, ark4, initial_step, rosw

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
