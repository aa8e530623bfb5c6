"""The integration loop of a run: the segments in order until the end, a failure, an interrupt
or the steady state; dopri5 and ark4 many segments per compiled call (:mod:`.batched`), the other
methods (and the numpy reference) one segment per call (:mod:`.segments`). Python runs only
between chunks of compiled steps (the step cap and the interrupt flag) and at cycle boundaries
(the steady stop)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .batched import integrate_ark4_batched, integrate_dopri5_batched
from .runstate import RunState
from .segments import integrate_segment

if TYPE_CHECKING:
    from .progress import ProgressBar

# step attempts per call of the compiled integrators: the interrupt flag is checked between calls
# (a resumed call continues the same step sequence, so chunking does not change results)
_CHUNK_STEPS = 500

# the methods whose segments run in compiled batches (numerics/drive.py); the others (and the numpy
# reference) one segment per call: a test empties it to compare the two paths bit for bit
_BATCHED = ("dopri5", "ark4")


def integrate(run: RunState, reference: bool, bar: ProgressBar | None) -> None:
    """Integrate the segments of ``run.plan`` in order into ``run`` until the end, a failure, an
    interrupt or the steady state (``reference``: with the numpy right-hand side)."""
    method = run.plan.method
    if method in _BATCHED and not reference:
        if method == "ark4":
            integrate_ark4_batched(run, bar, _CHUNK_STEPS)
        else:
            integrate_dopri5_batched(run, bar, _CHUNK_STEPS)
        return
    _integrate_segments(run, reference, bar)


def _integrate_segments(run: RunState, reference: bool, bar: ProgressBar | None) -> None:
    """:func:`integrate` one segment per call (rosw, rkc, the solve_ivp methods, the reference)."""
    if reference:  # the numpy oracle: imported only for verification runs
        from ..numerics.reference import reference_rhs
    sw, plan = run.sw, run.plan
    t_out = plan.t_out
    lo = np.searchsorted(t_out, plan.starts + 1e-12, side="right")
    hi = np.searchsorted(t_out, plan.breaks - 1e-12, side="left")
    for i_seg, t1 in enumerate(plan.breaks):
        if run.interrupted:  # between segments (and before the first)
            run.stop_interrupted()
            return
        stim = plan.stims[i_seg]
        fun = reference_rhs(sw, stim) if reference else None
        inside = t_out[lo[i_seg] : hi[i_seg]]
        t_eval = np.append(inside, t1)
        seg = integrate_segment(sw, plan.method, fun, stim, run.t0, t1, run.y, t_eval, plan.atol,
                                run.h_prev, run.signals, _CHUNK_STEPS)  # fmt: skip
        run.count(seg)
        good = np.isfinite(seg.y).all(axis=0)
        if seg.status < 0 or not good.all() or seg.t.size != t_eval.size:
            run.fail(seg, i_seg, inside.size, fun)
            return
        run.keep_segment(seg, t1, inside.size)
        if bar:
            bar.update(completed=float(t1))
        if run.cycle_end(t1):
            return
