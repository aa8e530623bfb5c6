"""How a run ends: its status codes (``Result.status``), the one map from the integrators'
:class:`~anguilliform.numerics.status.Status` to them, and the errors a run raises."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..numerics.status import Status

if TYPE_CHECKING:
    from .result import Result

__all__ = [
    "FAILED",
    "FINISHED",
    "INTERRUPTED",
    "STEP_CAP",
    "SimulationError",
    "SimulationInterrupted",
    "result_status",
]

# Result.status (dataset attribute ``status``); 0 and below, distinct from the numerics' Status
FINISHED, FAILED, STEP_CAP, INTERRUPTED = 0, -1, -2, -3

# the run status of a segment whose integrator call ended with a numerics Status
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


class SimulationError(RuntimeError):
    """The integration failed or a quantity became non-finite.

    Attributes
    ----------
    time : float
        Simulated time (s) at which the failure was detected.
    quantity : str
        The state entry (or its derivative) that went non-finite, or the solver's message.
    partial : Result | None
        The result up to the last good output sample.
    """

    def __init__(self, message: str, time: float, quantity: str, partial: Result | None):
        super().__init__(message)
        self.time = time
        self.quantity = quantity
        self.partial = partial


class SimulationInterrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM arrived during :func:`~anguilliform.simulate`; the run
    stopped cleanly.

    A subclass of :class:`KeyboardInterrupt`, not of :class:`SimulationError`, so that an
    interrupt keeps its usual meaning in library code: ``except SimulationError`` (or
    ``except Exception``) around a run does not swallow it, ``except KeyboardInterrupt`` catches it.

    Attributes
    ----------
    time : float
        Simulated time (s) reached.
    signum : int
        The signal (``signal.SIGINT`` or ``signal.SIGTERM``).
    partial : Result
        The result up to ``time`` (also written to ``output`` when one was given).
    """

    def __init__(self, message: str, time: float, signum: int, partial: Result | None):
        super().__init__(message)
        self.time = time
        self.signum = signum
        self.partial = partial
