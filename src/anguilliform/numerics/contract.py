"""The one contract of the compiled integrators: their options and their result.

Every method (:func:`.dopri5.dopri5`, :func:`.rkc.rkc`, :func:`.rosw.rosw`, :func:`.ark.ark4`)
is called as ``method(t0, t1, y0, t_eval, options, work, p)``: integrate dy/dt =
``rhs_kernel(t, y, p)`` from t0 to t1 (s) from y0 (n,), sampling y at the times t_eval (s) in
(t0, t1], with the :class:`Options`; ``work`` (n + 2,) is the state a method carries between the
calls of one segment (rkc's spectral radius; unused by the others). Each returns an
:class:`Outcome`. The multi-segment drivers (:mod:`.drive`) take the segments as a
:class:`SegmentPlan` and where they stand as a :class:`Cursor`. numba passes and returns these
NamedTuples as values.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .status import Status


class Options(NamedTuple):
    """The step options of one call."""

    rtol: float  # relative tolerance
    atol: np.ndarray  # (n,) absolute tolerance per state entry
    h0: float  # first step (s); rkc: <= 0 chooses one from the spectral radius
    max_step: float  # largest step (s)
    max_steps: int  # step attempts allowed in this call (accepted or rejected)


class Outcome(NamedTuple):
    """The result of one call.

    ``Y[:, :n_eval]`` holds y at ``t_eval[:n_eval]``; (t, y) is where the call stopped (t1 on
    OK). ``h_last`` is the step the next call (segment) starts with: the last accepted step
    (ark4: the step its controller chose, if the last one was cut short to end on t1); where
    the calls end at stimulus switches (:func:`.control.restarts_at_switches`; dopri5, ark4) the
    step the controller proposed after the call's first accepted step;
    ``h_next`` the step proposed after it, to resume a call stopped by BUDGET. ``nfev``
    right-hand-side evaluations, ``n_steps`` step attempts.
    """

    Y: np.ndarray  # (n, len(t_eval))
    n_eval: int
    y: np.ndarray  # (n,)
    t: float  # s
    h_last: float  # s
    h_next: float  # s
    nfev: int
    n_steps: int
    status: Status


class SegmentPlan(NamedTuple):
    """Segments of a run for the drivers: segment i ends at ``breaks[i]`` (s) with the stimulus
    ``stims[i]`` (n_segments, n_act) and samples at ``eval_t[eval_off[i] : eval_off[i + 1]]``
    (s; the last one is breaks[i])."""

    breaks: np.ndarray
    stims: np.ndarray
    eval_t: np.ndarray
    eval_off: np.ndarray


class Cursor(NamedTuple):
    """Where a driver stands: segment ``i_seg`` at (t, y) with the step h (s), after ``steps``
    attempts and ``n_done`` samples in it (0 and 0 at its start)."""

    i_seg: int
    t: float
    y: np.ndarray
    h: float
    steps: int
    n_done: int


class Batch(NamedTuple):
    """The result of a multi-segment driver call: where it stopped (``at``), the right-hand-side
    evaluations of the segments it finished or resumed, its status, and the :class:`Outcome` of
    its last integrator call (that of the failed segment when status is neither OK nor BUDGET)."""

    at: Cursor
    nfev: int
    status: Status
    last: Outcome
