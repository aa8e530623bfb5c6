"""The choice of integrator for a swimmer: ``simulation.method``, with 'auto' resolved by the
spectrum of the mechanical Jacobian (docs/solvers.md, docs/performance.md).

The policy belongs to the integrators, not to the model: the model gives the spectrum
(:meth:`anguilliform.model.swimmer.Swimmer.spectrum`), the driver asks this module which method to
run (``driver.guards.solver_method``).
"""

from __future__ import annotations

import numpy as np

from ..config.tolerances import METHOD_TOLERANCES
from ..model.swimmer import Swimmer

__all__ = ["solver_method", "solver_tolerances"]


def solver_method(sw: Swimmer) -> str:
    """The integrator to use for ``sw``: ``simulation.method``, with 'auto' resolved.

    'auto' (by measurement, docs/solvers.md and docs/performance.md): the compiled explicit
    'dopri5', unless the problem is stiff with its stiff eigenvalues on the negative real axis
    (largest imaginary part below 5 % of the radius: damped bending modes). Then, above a
    spectral radius of 3000/s (N > 35), the IMEX pair 'ark4' for the prescribed and the
    square-wave muscle drives (stiff part implicit, O(N) per step, order 4: fewer steps than
    'rosw' and 'rkc' at every N measured); for the CPG drive 'rkc' above 10000/s and 'rosw'
    above 2e5/s (its switches, inside steps, cost the IMEX pair accuracy). Undamped bodies
    (imaginary stiff eigenvalues) stay with dopri5.
    """
    method = sw.config.simulation.method
    if method != "auto":
        return method
    ev = sw.spectrum()
    rho = float(np.abs(ev).max())
    if float(np.abs(ev.imag).max()) >= 0.05 * rho:
        return "dopri5"
    if sw.config.drive.kind != "cpg":
        return "ark4" if rho > 3000.0 else "dopri5"
    if rho > 2.0e5:
        return "rosw"
    if rho > 10000.0:
        return "rkc"
    return "dopri5"


def solver_tolerances(sw: Swimmer, method: str) -> tuple[float, float]:
    """(rtol, atol) of a run of ``sw`` with ``method``: the accuracy level's entry for the drive
    and method in ``config.tolerances.METHOD_TOLERANCES`` where it has one and neither
    ``simulation.rtol`` nor ``simulation.atol`` was given; the configuration's otherwise."""
    sim = sw.config.simulation
    entry = METHOD_TOLERANCES.get(sim.accuracy, {}).get((sw.config.drive.kind, method))
    if entry is None or sim.model_fields_set & {"rtol", "atol"}:
        return sim.rtol, sim.atol
    return entry
