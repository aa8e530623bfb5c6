"""Consecutive segments of a run in one compiled call: the driver's per-segment loop moved out of
Python for dopri5 (the method of every preset at N = 21) and ark4 (the muscle drive's above N ≈ 35).

A run is cut into segments at every cycle boundary and stimulus switch (hundreds per simulated
second under the muscle drive). Calling the compiled integrator once per segment from Python
unboxes the nested parameter tuple and builds the segment's arrays every time, which cost as much
as the integration of a short segment. :func:`dopri5_segments` instead runs, segment after
segment, the step loop of :func:`.dopri5.dopri5` (``dopri5_steps``, inlined) with the arguments
the Python loop gave dopri5 (the same t0, t1, initial step, output times and step budgets), so its
results are bit-identical to it. :func:`ark4_segments` does the same with whole calls of
:func:`.ark.ark4`, one per segment, as ``_segments.segment_implicit`` made them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .ark import ark4_steps
from .dopri5 import BUDGET, OK, dopri5_steps

# Status of the drivers besides their integrator's own (dopri5: OK, BUDGET, NON_FINITE,
# STEP_TOO_SMALL; ark4 also TOO_MANY_STEPS = -3): a segment finished but one of its output samples
# is not finite (the driver stops after it). Distinct from every integrator status.
BAD_SAMPLE = -4


@njit(cache=True, error_model="numpy")
def _all_finite(Y, a, b):
    """Whether every entry of the columns a..b-1 of Y is finite."""
    for j in range(a, b):
        for i in range(Y.shape[0]):
            if not np.isfinite(Y[i, j]):
                return False
    return True


@njit(cache=True, error_model="numpy")
def dopri5_segments(
    i_seg, i_stop, breaks, stims, eval_t, eval_off, base, t, y, h, steps, n_done, rtol, atol,
    max_step, max_steps, chunk, Y_out, p,
):  # fmt: skip
    """Integrate the segments i_seg .. i_stop-1 of a run with dopri5's step loop.

    Segment i runs from the end of segment i-1 (its state: the dense output at its end) to
    ``breaks[i]`` (s) with the stimulus ``stims[i]`` (written into ``p.stim``), its output times
    ``eval_t[eval_off[i] : eval_off[i + 1]]`` (the last one is breaks[i]) and first step the last
    accepted step of segment i-1; its samples go into the columns ``eval_off[i] - base ..`` of
    ``Y_out`` (n_state, ...). Each run of the step loop gets at most min(chunk, max_steps - steps)
    step attempts, as the Python loop gave it.

    ``t, y, h, steps, n_done`` are where segment i_seg stands: at its start (steps = n_done = 0,
    h the first step) or where a previous call stopped with BUDGET (h the proposed next step,
    ``steps`` attempts and ``n_done`` samples made in the segment).

    Returns ``(i_seg, t, y, h, steps, n_done, nfev, status)``. OK: segments up to i_seg - 1
    finished, i_seg is the next one (``i_seg == i_stop``, or ``chunk`` attempts were used by this
    call: the caller checks its interrupt flag between calls), (t, y) its start and h the last
    accepted step. BUDGET: segment i_seg stopped inside after a dopri5 call used its budget
    (resume with the returned values unless ``steps >= max_steps``, the step cap). BAD_SAMPLE:
    segment i_seg finished with a non-finite sample. Otherwise dopri5's failure status inside
    segment i_seg. ``nfev`` counts this call's right-hand-side evaluations.
    """
    nfev = 0
    attempts = 0
    while i_seg < i_stop:
        t1 = breaks[i_seg]
        p.stim[:] = stims[i_seg]
        a = eval_off[i_seg] + n_done
        b = eval_off[i_seg + 1]
        budget = min(chunk, max_steps - steps)
        Y, n_eval, y_end, t_end, h_last, h_next, nf, ns, status = dopri5_steps(
            t, t1, y, eval_t[a:b], rtol, atol, h, max_step, budget, p
        )  # fmt: skip
        Y_out[:, a - base : a - base + n_eval] = Y[:, :n_eval]
        n_done += n_eval
        nfev += nf
        steps += ns
        attempts += ns
        if status == BUDGET:
            return i_seg, t_end, y_end, h_next, steps, n_done, nfev, BUDGET
        if status != OK:
            return i_seg, t_end, y_end, h_next, steps, n_done, nfev, status
        if not _all_finite(Y_out, eval_off[i_seg] - base, b - base):
            return i_seg, t_end, y_end, h_last, steps, n_done, nfev, BAD_SAMPLE
        y = Y_out[:, b - 1 - base].copy()  # the next segment starts from the dense output at t1
        t, h, steps, n_done = t1, h_last, 0, 0
        i_seg += 1
        if attempts >= chunk:
            break
    return i_seg, t, y, h, steps, n_done, nfev, OK


@njit(cache=True, error_model="numpy")
def ark4_segments(
    i_seg, i_stop, breaks, stims, eval_t, eval_off, base, t, y, h, rtol, atol, max_step, max_steps,
    chunk_nfev, Y_out, p,
):  # fmt: skip
    """Integrate the segments i_seg .. i_stop-1 of a run with one :func:`.ark.ark4` call each.

    Segment i runs from (t, y), the end of segment i-1, to ``breaks[i]`` (s) with the stimulus
    ``stims[i]`` (written into ``p.stim``), output times ``eval_t[eval_off[i] : eval_off[i + 1]]``
    (the last one is breaks[i]), first step h (the previous call's h_last) and at most
    ``max_steps`` attempted steps; its samples go into the columns ``eval_off[i] - base ..`` of
    ``Y_out``. After a segment that brings this call's evaluations to ``chunk_nfev`` or more the
    call returns, so that the caller sees its interrupt flag.

    Returns ``(i_seg, t, y, h, nfev, status, fail)``: segments up to i_seg - 1 finished, (t, y)
    the start of segment i_seg and h its first step, nfev the evaluations of the finished
    segments. status OK, or, when segment i_seg failed, ark4's status or BAD_SAMPLE (ark4
    finished it, a sample is not finite); then ``fail`` is that ark4 call's (Y, h_last, nfev,
    t_fail) for the caller to record as the per-segment loop does.
    """
    nfev = 0
    none = (np.empty((y.shape[0], 0)), 0.0, 0, t)
    while i_seg < i_stop:
        t1 = breaks[i_seg]
        p.stim[:] = stims[i_seg]
        a = eval_off[i_seg]
        b = eval_off[i_seg + 1]
        Y, _, h_last, nf, status, t_fail = ark4_steps(t, t1, y, eval_t[a:b], rtol, atol, h,
                                                      max_step, p, max_steps)  # fmt: skip
        if status != OK:
            return i_seg, t, y, h, nfev, status, (Y, h_last, nf, t_fail)
        if not _all_finite(Y, 0, b - a):
            return i_seg, t, y, h, nfev, BAD_SAMPLE, (Y, h_last, nf, t_fail)
        Y_out[:, a - base : b - base] = Y
        nfev += nf
        y = Y_out[:, b - 1 - base].copy()  # as the per-segment loop: the sample at t1
        t, h = t1, h_last
        i_seg += 1
        if nfev >= chunk_nfev:
            break
    return i_seg, t, y, h, nfev, OK, none
