"""The compiled integrators, in one namespace (dopri5, rkc, rosw, ark4, Jacobians, status codes).

They live in :mod:`.dopri5`, :mod:`.rkc`, :mod:`.rosw` and :mod:`.ark` (with their banded solve in
:mod:`.wsolve`) and :mod:`.jacobian`, the multi-segment dopri5 driver in :mod:`.drive`; every one calls
``model.rhs.rhs_kernel(t, y, p)`` with no Python in its loop.
"""

from .ark import ark4
from .dopri5 import BUDGET, NON_FINITE, OK, STEP_TOO_SMALL, dopri5, initial_step
from .drive import BAD_SAMPLE, dopri5_segments
from .jacobian import fd_jacobian, spectral_radius
from .rkc import rkc
from .rosw import STEP_LIMIT, TOO_MANY_STEPS, rosw
from .wsolve import chain_factor, chain_solve, muscle_partials

__all__ = [
    "BAD_SAMPLE", "BUDGET", "NON_FINITE", "OK", "STEP_LIMIT", "STEP_TOO_SMALL", "TOO_MANY_STEPS",
    "ark4", "chain_factor", "chain_solve", "dopri5", "dopri5_segments", "fd_jacobian", "initial_step",
    "muscle_partials", "rkc", "rosw", "spectral_radius",
]  # fmt: skip
