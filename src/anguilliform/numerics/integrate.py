"""The compiled integrators, in one namespace (dopri5, rkc, rosw, ark4, their contract and status,
the multi-segment drivers, Jacobians).

They live in :mod:`.dopri5`, :mod:`.rkc`, :mod:`.rosw` and :mod:`.ark` (with their banded solve in
:mod:`.wsolve`) and :mod:`.jacobian`, the multi-segment dopri5 driver in :mod:`.drive`; every one calls
``model.rhs.rhs_kernel(t, y, p)`` with no Python in its loop. Every method has the signature
and result of :mod:`.contract` (``METHODS``); its status is a :class:`.status.Status`; the error
norm and the step-size controllers are in :mod:`.control`.
"""

from .ark import ark4
from .contract import Batch, Cursor, Options, Outcome, SegmentPlan
from .dopri5 import dopri5, initial_step
from .drive import ark4_segments, dopri5_segments
from .jacobian import fd_jacobian, spectral_radius
from .rkc import rkc
from .rosw import rosw
from .status import Status
from .wsolve import chain_factor, chain_solve, muscle_partials

METHODS = {"dopri5": dopri5, "rkc": rkc, "rosw": rosw, "ark4": ark4}  # one signature: .contract

__all__ = [
    "METHODS", "Batch", "Cursor", "Options", "Outcome", "SegmentPlan", "Status", "ark4",
    "ark4_segments", "chain_factor", "chain_solve", "dopri5", "dopri5_segments", "fd_jacobian",
    "initial_step", "muscle_partials", "rkc", "rosw", "spectral_radius",
]  # fmt: skip
