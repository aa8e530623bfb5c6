"""Consecutive segments of a run in one compiled call: the driver's per-segment loop moved out of
Python for dopri5 (the method of every preset at N = 21) and ark4 (the muscle drive's above N ≈ 35).

A run is cut into segments at every cycle boundary and stimulus switch (hundreds per simulated
second under the muscle drive). Calling the compiled integrator once per segment from Python
unboxes the nested parameter tuple and builds the segment's arrays every time, which cost as much
as the integration of a short segment. :func:`dopri5_segments` instead runs, segment after
segment, the step loop of :func:`.dopri5.dopri5` (``dopri5_steps``, inlined) with the arguments
the Python loop gave dopri5 (the same t0, t1, initial step, output times and step budgets), so its
results are bit-identical to it. :func:`ark4_segments` does the same with whole calls of
:func:`.ark.ark4`, one per segment, as ``driver.segments.segment_implicit`` makes them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .ark import ark4_steps
from .arrays import copy_block, copy_into
from .contract import Batch, Cursor, Options, Outcome
from .dopri5 import dopri5_steps
from .status import Status


@njit(cache=True, error_model="numpy")
def _all_finite(Y, a, b):
    """Whether every entry of the columns a..b-1 of Y is finite."""
    for j in range(a, b):
        for i in range(Y.shape[0]):
            if not np.isfinite(Y[i, j]):
                return False
    return True


@njit(cache=True, error_model="numpy")
def _start(at):
    """The :class:`.contract.Outcome` a driver reports before its first integrator call."""
    return Outcome(np.empty((at.y.shape[0], 0)), 0, at.y, at.t, at.h, at.h, 0, 0, Status.OK)


@njit(cache=True, error_model="numpy")
def dopri5_segments(plan, at, i_stop, base, opts, chunk, Y_out, p):
    """Integrate the segments ``at.i_seg`` .. i_stop-1 of a :class:`.contract.SegmentPlan` with
    dopri5's step loop.

    Segment i runs from the end of segment i-1 (its state: the dense output at its end) to
    ``plan.breaks[i]`` (s) with the stimulus ``plan.stims[i]`` (written into ``p.stim``), its
    output times ``plan.eval_t[plan.eval_off[i] : plan.eval_off[i + 1]]`` (the last one is
    breaks[i]) and first step the last accepted step of segment i-1; its samples go into the
    columns ``eval_off[i] - base ..`` of ``Y_out`` (n_state, ...). Each run of the step loop gets
    at most min(chunk, opts.max_steps - steps) step attempts, as the Python loop gave it
    (``opts.h0`` is unused: the step is the cursor's).

    The :class:`.contract.Cursor` ``at`` is where segment at.i_seg stands: at its start
    (steps = n_done = 0, h the first step) or where a previous call stopped with BUDGET (h the
    proposed next step, ``steps`` attempts and ``n_done`` samples made in the segment).

    Returns a :class:`.contract.Batch`. OK: segments up to at.i_seg - 1 finished, at.i_seg is the
    next one (``i_seg == i_stop``, or ``chunk`` attempts were used by this call: the caller checks
    its interrupt flag between calls), (t, y) its start and h the last accepted step. BUDGET:
    segment at.i_seg stopped inside after a dopri5 call used its budget (resume with the returned
    cursor unless ``steps >= opts.max_steps``, the step cap). BAD_SAMPLE: segment at.i_seg
    finished with a non-finite sample. Otherwise dopri5's failure status inside segment at.i_seg.
    ``nfev`` counts this call's right-hand-side evaluations.
    """
    i_seg, t, y, h, steps, n_done = at
    breaks, stims, eval_t, eval_off = plan
    last = _start(at)
    nfev = 0
    attempts = 0
    while i_seg < i_stop:
        t1 = breaks[i_seg]
        copy_into(p.stim, stims[i_seg])
        a = eval_off[i_seg] + n_done
        b = eval_off[i_seg + 1]
        budget = min(chunk, opts.max_steps - steps)
        call = Options(opts.rtol, opts.atol, h, opts.max_step, budget)
        last = dopri5_steps(t, t1, y, eval_t[a:b], call, p)
        n_eval = last.n_eval
        copy_block(Y_out, a - base, last.Y, n_eval)
        n_done += n_eval
        nfev += last.nfev
        steps += last.n_steps
        attempts += last.n_steps
        if last.status != Status.OK:  # BUDGET, or a failure inside the segment
            at = Cursor(i_seg, last.t, last.y, last.h_next, steps, n_done)
            return Batch(at, nfev, last.status, last)
        if not _all_finite(Y_out, eval_off[i_seg] - base, b - base):
            at = Cursor(i_seg, last.t, last.y, last.h_last, steps, n_done)
            return Batch(at, nfev, Status.BAD_SAMPLE, last)
        y = Y_out[:, b - 1 - base].copy()  # the next segment starts from the dense output at t1
        t, h, steps, n_done = t1, last.h_last, 0, 0
        i_seg += 1
        if attempts >= chunk:
            break
    return Batch(Cursor(i_seg, t, y, h, steps, n_done), nfev, Status.OK, last)


@njit(cache=True, error_model="numpy")
def ark4_segments(plan, at, i_stop, base, opts, chunk_nfev, Y_out, p):
    """Integrate the segments ``at.i_seg`` .. i_stop-1 of a :class:`.contract.SegmentPlan` with
    one :func:`.ark.ark4` call each.

    Segment i runs from (t, y), the end of segment i-1, to ``plan.breaks[i]`` (s) with the
    stimulus ``plan.stims[i]`` (written into ``p.stim``), output times
    ``plan.eval_t[plan.eval_off[i] : plan.eval_off[i + 1]]`` (the last one is breaks[i]), first
    step h (the previous call's h_last) and at most ``opts.max_steps`` attempted steps; its
    samples go into the columns ``eval_off[i] - base ..`` of ``Y_out``. After a segment that
    brings this call's evaluations to ``chunk_nfev`` or more the call returns, so that the
    caller sees its interrupt flag. ``at`` is the start of segment at.i_seg (its steps and
    n_done are 0), ``opts.h0`` unused.

    Returns a :class:`.contract.Batch`: segments up to at.i_seg - 1 finished, (t, y) the start
    of segment at.i_seg and h its first step, nfev the evaluations of the finished segments.
    status OK, or, when segment at.i_seg failed, ark4's status or BAD_SAMPLE (ark4 finished it,
    a sample is not finite); then ``last`` is that ark4 call's outcome, for the caller to record
    as the per-segment loop does.
    """
    i_seg, t, y, h = at.i_seg, at.t, at.y, at.h
    breaks, stims, eval_t, eval_off = plan
    last = _start(at)
    nfev = 0
    while i_seg < i_stop:
        t1 = breaks[i_seg]
        copy_into(p.stim, stims[i_seg])
        a = eval_off[i_seg]
        b = eval_off[i_seg + 1]
        call = Options(opts.rtol, opts.atol, h, opts.max_step, opts.max_steps)
        last = ark4_steps(t, t1, y, eval_t[a:b], call, p)
        if last.status != Status.OK:
            return Batch(Cursor(i_seg, t, y, h, 0, 0), nfev, last.status, last)
        if not _all_finite(last.Y, 0, b - a):
            return Batch(Cursor(i_seg, t, y, h, 0, 0), nfev, Status.BAD_SAMPLE, last)
        copy_block(Y_out, a - base, last.Y, b - a)
        nfev += last.nfev
        y = Y_out[:, b - 1 - base].copy()  # as the per-segment loop: the sample at t1
        t, h = t1, last.h_last
        i_seg += 1
        if nfev >= chunk_nfev:
            break
    return Batch(Cursor(i_seg, t, y, h, 0, 0), nfev, Status.OK, last)
