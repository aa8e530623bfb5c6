"""One segment of a run (no stimulus switch inside), integrated by each family of methods: the
compiled dopri5 and rkc in resumable chunks, the compiled Rosenbrock-W in one capped call, and the
solve_ivp methods with a guarded right-hand side. Every path stops at ``simulation.max_steps`` and
(except rosw) at the interrupt flag, returning the samples reached.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._guards import Abort, Signals
from .model.swimmer import Swimmer
from .results import INTERRUPTED, STEP_CAP


@dataclass
class Segment:
    """Samples t (n,) s and y (n_state, n) of a segment, its status (0 ok, or a Result status),
    message, solver counts, last step h_last (s) and the time t_stop (s) it reached."""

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
    from .numerics.integrate import BUDGET, dopri5, initial_step, rkc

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
            return Segment(t_eval[:n_done], np.hstack(cols), STEP_CAP, msg, nfev, t_stop=t)
        if signals.signum:
            msg = f"interrupted at t = {t:.6g} s"
            return Segment(t_eval[:n_done], np.hstack(cols), INTERRUPTED, msg, nfev, t_stop=t)
    Yall = np.hstack(cols)
    if status != 0:
        return Segment(
            t_eval[:n_done], Yall, -1, f"step size underflow at t = {t:.6g} s", nfev, t_stop=t
        )
    return Segment(t_eval, Yall, 0, "ok", nfev, h_last=h_last, t_stop=t1)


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


def segment_rosw(
    sw: Swimmer, fun: Callable | None, stim: np.ndarray, t0: float, t1: float, y0: np.ndarray,
    t_eval: np.ndarray, atol: np.ndarray, h_prev: float, args: tuple,
) -> Segment:  # fmt: skip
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
        return Segment(t_eval[:n_ok], Y[:, :n_ok], STEP_CAP, msg, nfev, t_stop=t_fail)
    if status != 0:
        n_ok = int(np.searchsorted(t_eval, t_fail, side="right"))
        msg = f"step size underflow at t = {t_fail:.6g} s"
        return Segment(t_eval[:n_ok], Y[:, :n_ok], -1, msg, nfev, t_stop=t_fail)
    return Segment(t_eval, Y, 0, "ok", nfev, h_last=h_last, t_stop=t1)
