"""Runs whose segments are integrated many per compiled call (:mod:`anguilliform.numerics.drive`):
dopri5, and ark4, with the same calls as the per-segment loop of :mod:`anguilliform.simulate`
and so the same results (tests/test_drive.py)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ._guards import Signals
from ._io import ProgressBar
from ._runstate import RunState, cycle_end, failed
from ._segments import EvalLayout, Plan, Segment, eval_layout, implicit_segment, result_status
from .model.swimmer import Swimmer
from .numerics.status import Status
from .results import FINISHED, INTERRUPTED

if TYPE_CHECKING:
    from .numerics.contract import Cursor, Options, SegmentPlan


def integrate_dopri5_batched(
    sw: Swimmer, plan: Plan, run: RunState, signals: Signals, bar: ProgressBar | None, chunk: int
) -> None:
    """``simulate._integrate`` for dopri5: the segments up to each cycle boundary in compiled calls
    (``numerics.drive.dopri5_segments``: the same dopri5 calls as the per-segment loop, so the
    same results), back in Python every ``chunk`` step attempts for the interrupt flag
    and the step cap, and at every cycle boundary for its speed (stop='steady')."""
    from .numerics.contract import Cursor
    from .numerics.drive import dopri5_segments

    sim = sw.config.simulation
    lay = eval_layout(plan.t_out, plan.starts, plan.breaks, 1.0 / sw.config.frequency)
    p = sw.kernel_args(plan.stims[0])  # its stimulus is overwritten segment by segment
    segs, opts = _plan_records(plan, lay, sim)
    at = Cursor(0, run.t0, run.y, _first_step(sw, plan, run), 0, 0)
    i = 0
    while i < plan.breaks.size:
        i_stop, base = int(lay.stop[i]), int(lay.off[i])
        Y_out = np.empty((run.y.size, int(lay.off[i_stop]) - base))
        while i < i_stop:
            if at.steps == 0 and signals.signum:  # between segments (and before the first)
                run.status = INTERRUPTED
                return
            out = dopri5_segments(segs, at, i_stop, base, opts, chunk, Y_out, p)
            at = out.at
            run.stats["nfev"] += out.nfev
            record_batch(run, plan, lay, Y_out, base, i, at.i_seg, bar)
            i = at.i_seg
            if out.status == Status.OK:
                run.h_prev = at.h
            elif out.status != Status.BUDGET or at.steps >= sim.max_steps or signals.signum:
                batch_failed(sw, plan, run, lay, Y_out[:, int(lay.off[i]) - base :], at,
                             out.status, signals)  # fmt: skip
                return
        if cycle_end(sw, run, float(plan.breaks[i - 1])):
            return


def integrate_ark4_batched(
    sw: Swimmer, plan: Plan, run: RunState, signals: Signals, bar: ProgressBar | None, chunk: int
) -> None:
    """``simulate._integrate`` for ark4: the segments up to each cycle boundary in compiled calls
    (``numerics.drive.ark4_segments``: the ark4 calls of the per-segment loop, so the same
    results), back in Python after ``6 chunk`` evaluations for the interrupt flag and at
    every cycle boundary for its speed. A segment that fails inside a batch is recorded (and
    diagnosed) from its ark4 call as the per-segment loop records it."""
    from .numerics.contract import Cursor
    from .numerics.drive import ark4_segments

    sim = sw.config.simulation
    lay = eval_layout(plan.t_out, plan.starts, plan.breaks, 1.0 / sw.config.frequency)
    p = sw.kernel_args(plan.stims[0])  # its stimulus is overwritten segment by segment
    segs, opts = _plan_records(plan, lay, sim)
    at = Cursor(0, run.t0, run.y, _first_step(sw, plan, run), 0, 0)
    i = 0
    while i < plan.breaks.size:
        i_stop, base = int(lay.stop[i]), int(lay.off[i])
        Y_out = np.empty((run.y.size, int(lay.off[i_stop]) - base))
        while i < i_stop:
            if signals.signum:  # between segments (and before the first)
                run.status = INTERRUPTED
                return
            out = ark4_segments(segs, at, i_stop, base, opts, 6 * chunk, Y_out, p)
            at = out.at
            run.stats["nfev"] += out.nfev
            record_batch(run, plan, lay, Y_out, base, i, at.i_seg, bar)
            i = at.i_seg
            run.h_prev = at.h
            if out.status != Status.OK:  # segment i failed: recorded as by the per-segment loop
                last = out.last
                t_eval = lay.t[int(lay.off[i]) : int(lay.off[i + 1])]
                t1 = float(plan.breaks[i])
                seg = implicit_segment(sw, out.status, last.Y, run.t0, t1, t_eval, last.nfev,
                                       last.h_last, last.t)  # fmt: skip
                _record_failed(sw, plan, run, seg, i, t1, t_eval.size - 1, signals)
                return
        if cycle_end(sw, run, float(plan.breaks[i - 1])):
            return


def record_batch(
    run: RunState, plan: Plan, lay: EvalLayout, Y_out: np.ndarray, base: int, i0: int, i1: int,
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


def batch_failed(
    sw: Swimmer, plan: Plan, run: RunState, lay: EvalLayout, Y: np.ndarray, at: Cursor,
    status: int, signals: Signals,
) -> None:  # fmt: skip
    """Record segment ``at.i_seg`` of a compiled batch, stopped at at.t (s) with step at.h (s)
    after ``at.steps`` attempts and ``at.n_done`` samples (the first columns of Y): the step cap
    or an interrupt (status BUDGET), a step-size underflow or a non-finite sample (BAD_SAMPLE);
    the same records as the per-segment loop's."""
    sim = sw.config.simulation
    i, t, h, steps, n_done = at.i_seg, at.t, at.h, at.steps, at.n_done
    t_eval = lay.t[int(lay.off[i]) : int(lay.off[i + 1])]
    t0, t1 = float(plan.starts[i]), float(plan.breaks[i])
    Y = Y[:, :n_done]
    code = result_status(status, capped=steps >= sim.max_steps)
    if status == Status.BAD_SAMPLE:
        seg = Segment(t_eval, Y, FINISHED, "ok", 0, h_last=h, t_stop=t1)
    elif status == Status.BUDGET and steps >= sim.max_steps:
        msg = (
            f"simulation.max_steps = {sim.max_steps} solver steps used in the segment "
            f"{t0:.6g} s -> {t1:.6g} s, stopped at t = {t:.6g} s (step {h:.3g} s): "
            "the problem is too stiff or unstable for these parameters"
        )
        seg = Segment(t_eval[:n_done], Y, code, msg, 0, t_stop=t)
    elif status == Status.BUDGET:
        seg = Segment(t_eval[:n_done], Y, code, f"interrupted at t = {t:.6g} s", 0, t_stop=t)
    else:
        seg = Segment(
            t_eval[:n_done], Y, code, f"step size underflow at t = {t:.6g} s", 0, t_stop=t
        )
    _record_failed(sw, plan, run, seg, i, t1, t_eval.size - 1, signals)


def _plan_records(plan: Plan, lay: EvalLayout, sim: Any) -> tuple[SegmentPlan, Options]:
    """The drivers' :class:`SegmentPlan` of a run and its step options (the first step is the
    cursor's, ``h0`` unused)."""
    from .numerics.contract import Options, SegmentPlan

    segs = SegmentPlan(plan.breaks, plan.stims, lay.t, lay.off)
    return segs, Options(sim.rtol, plan.atol, 0.0, sim.max_step, sim.max_steps)


def _first_step(sw: Swimmer, plan: Plan, run: RunState) -> float:
    """The step (s) a batched run starts with: the last one of a resumed run, else Hairer's
    starting step (as the per-segment loop's first segment)."""
    from .numerics.integrate import initial_step

    if run.h_prev > 0.0:
        return run.h_prev
    with np.errstate(all="ignore"):
        return initial_step(sw.rhs_segment(plan.stims[0]), run.t0, run.y,
                            sw.config.simulation.rtol, plan.atol)  # fmt: skip


def _record_failed(
    sw: Swimmer, plan: Plan, run: RunState, seg: Segment, i: int, t1: float, last: int,
    signals: Signals,
) -> None:  # fmt: skip
    """Record the failed segment i (ending at t1, s; ``last`` its final output index) as the
    per-segment loop records it."""
    run.h_prev = seg.h_last
    run.stats["nfev"] += seg.nfev
    run.stats["segments"] += 1
    good = np.isfinite(seg.y).all(axis=0)
    failed(sw, plan, run, seg, good, sw.rhs_segment(plan.stims[i]), t1, last, signals)
