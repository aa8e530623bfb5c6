"""Runs whose segments are integrated many per compiled call (:mod:`anguilliform.numerics.drive`):
dopri5, and ark4, with the same calls as the per-segment loop of :mod:`.loop` and so the same
results (tests/test_drive.py)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..numerics.status import Status
from .errors import FINISHED, result_status
from .plan import EvalLayout, eval_layout
from .runstate import RunState
from .segments import Segment, implicit_segment

if TYPE_CHECKING:
    from ..numerics.contract import Cursor, Options, SegmentPlan
    from .progress import ProgressBar


def integrate_dopri5_batched(run: RunState, bar: ProgressBar | None, chunk: int) -> None:
    """The run with dopri5: the segments up to each cycle boundary in compiled calls
    (``numerics.drive.dopri5_segments``: the same dopri5 calls as the per-segment loop, so the
    same results), back in Python every ``chunk`` step attempts for the interrupt flag
    and the step cap, and at every cycle boundary for its speed (stop='steady')."""
    from ..numerics.contract import Cursor
    from ..numerics.drive import dopri5_segments

    sw, plan = run.sw, run.plan
    sim = sw.config.simulation
    lay = eval_layout(plan.t_out, plan.starts, plan.breaks, 1.0 / sw.config.frequency)
    p = sw.kernel_args(plan.stims[0])  # its stimulus is overwritten segment by segment
    segs, opts = _plan_records(run, lay)
    at = Cursor(0, run.t0, run.y, _first_step(run), 0, 0)
    i = 0
    while i < plan.breaks.size:
        i_stop, base = int(lay.stop[i]), int(lay.off[i])
        Y_out = np.empty((run.y.size, int(lay.off[i_stop]) - base))
        while i < i_stop:
            if at.steps == 0 and run.interrupted:  # between segments (and before the first)
                run.stop_interrupted()
                return
            out = dopri5_segments(segs, at, i_stop, base, opts, chunk, Y_out, p)
            at = out.at
            run.stats["nfev"] += out.nfev
            _keep(run, lay, Y_out, base, i, at.i_seg, bar)
            i = at.i_seg
            if out.status == Status.OK:
                run.h_prev = at.h
            elif out.status != Status.BUDGET or at.steps >= sim.max_steps or run.interrupted:
                batch_failed(run, lay, Y_out[:, int(lay.off[i]) - base :], at, out.status)
                return
        if run.cycle_end(float(plan.breaks[i - 1])):
            return


def integrate_ark4_batched(run: RunState, bar: ProgressBar | None, chunk: int) -> None:
    """The run with ark4: the segments up to each cycle boundary in compiled calls
    (``numerics.drive.ark4_segments``: the ark4 calls of the per-segment loop, so the same
    results), back in Python after ``6 chunk`` evaluations for the interrupt flag and at
    every cycle boundary for its speed. A segment that fails inside a batch is recorded (and
    diagnosed) from its ark4 call as the per-segment loop records it."""
    from ..numerics.contract import Cursor
    from ..numerics.drive import ark4_segments

    sw, plan = run.sw, run.plan
    lay = eval_layout(plan.t_out, plan.starts, plan.breaks, 1.0 / sw.config.frequency)
    p = sw.kernel_args(plan.stims[0])  # its stimulus is overwritten segment by segment
    segs, opts = _plan_records(run, lay)
    at = Cursor(0, run.t0, run.y, _first_step(run), 0, 0)
    i = 0
    while i < plan.breaks.size:
        i_stop, base = int(lay.stop[i]), int(lay.off[i])
        Y_out = np.empty((run.y.size, int(lay.off[i_stop]) - base))
        while i < i_stop:
            if run.interrupted:  # between segments (and before the first)
                run.stop_interrupted()
                return
            out = ark4_segments(segs, at, i_stop, base, opts, 6 * chunk, Y_out, p)
            at = out.at
            run.stats["nfev"] += out.nfev
            _keep(run, lay, Y_out, base, i, at.i_seg, bar)
            i = at.i_seg
            run.h_prev = at.h
            if out.status != Status.OK:  # segment i failed: recorded as by the per-segment loop
                last = out.last
                t_eval = lay.t[int(lay.off[i]) : int(lay.off[i + 1])]
                t1 = float(plan.breaks[i])
                seg = implicit_segment(sw, out.status, last.Y, run.t0, t1, t_eval, last.nfev,
                                       last.h_last, last.t)  # fmt: skip
                run.count(seg)
                run.fail(seg, i, t_eval.size - 1)
                return
        if run.cycle_end(float(plan.breaks[i - 1])):
            return


def _keep(
    run: RunState, lay: EvalLayout, Y_out: np.ndarray, base: int, i0: int, i1: int,
    bar: ProgressBar | None,
) -> None:  # fmt: skip
    """Store the finished segments i0 .. i1-1 of a compiled batch (none: nothing) and show the
    time reached."""
    if i1 == i0:
        return
    run.keep_batch(lay, Y_out, base, i0, i1)
    if bar:
        bar.update(completed=run.t0)


def batch_failed(run: RunState, lay: EvalLayout, Y: np.ndarray, at: Cursor, status: int) -> None:
    """Record segment ``at.i_seg`` of a compiled batch, stopped at at.t (s) with step at.h (s)
    after ``at.steps`` attempts and ``at.n_done`` samples (the first columns of Y): the step cap
    or an interrupt (status BUDGET), a step-size underflow or a non-finite sample (BAD_SAMPLE);
    the same records as the per-segment loop's."""
    sim = run.sw.config.simulation
    i, t, h, steps, n_done = at.i_seg, at.t, at.h, at.steps, at.n_done
    t_eval = lay.t[int(lay.off[i]) : int(lay.off[i + 1])]
    t0, t1 = float(run.plan.starts[i]), float(run.plan.breaks[i])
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
    run.count(seg)
    run.fail(seg, i, t_eval.size - 1)


def _plan_records(run: RunState, lay: EvalLayout) -> tuple[SegmentPlan, Options]:
    """The drivers' :class:`SegmentPlan` of a run and its step options (the first step is the
    cursor's, ``h0`` unused)."""
    from ..numerics.contract import Options, SegmentPlan

    sim: Any = run.sw.config.simulation
    plan = run.plan
    segs = SegmentPlan(plan.breaks, plan.stims, lay.t, lay.off)
    return segs, Options(sim.rtol, plan.atol, 0.0, sim.max_step, sim.max_steps)


def _first_step(run: RunState) -> float:
    """The step (s) a batched run starts with: the last one of a resumed run, else Hairer's
    starting step (as the per-segment loop's first segment)."""
    from ..numerics.integrate import initial_step

    if run.h_prev > 0.0:
        return run.h_prev
    with np.errstate(all="ignore"):
        return initial_step(run.sw.rhs_segment(run.plan.stims[0]), run.t0, run.y,
                            run.sw.config.simulation.rtol, run.plan.atol)  # fmt: skip
