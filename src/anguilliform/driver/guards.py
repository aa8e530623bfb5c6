"""What refuses or stops a run: the checks of the initial state and of the stiffness estimate,
the stop of a solve_ivp method from inside its right-hand side (:class:`Abort`), and the bounded
rerun that names the first non-finite quantity of a failed segment.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..model.swimmer import Swimmer, state_labels
from ..numerics import policy
from .errors import FAILED, SimulationError

if TYPE_CHECKING:
    from .signals import Signals

# right-hand-side evaluations allowed to the rerun that locates a failure (about a second)
_DIAGNOSIS_FEV = 20_000


class Abort(Exception):
    """Raised inside a solve_ivp right-hand side to stop at an interrupt or the step cap."""

    def __init__(self, status: int, message: str, t: float):
        super().__init__(message)
        self.status, self.message, self.t = status, message, t


def check_initial(sw: Swimmer, t0: float, y: np.ndarray, fun: Callable) -> None:
    """Refuse a non-finite initial state or rate of change before integrating (names the entry)."""
    labels = state_labels(sw)
    with np.errstate(all="ignore"):
        dy = fun(t0, y) if np.isfinite(y).all() else y
    for what, arr in (("initial state {} = {}", y), ("initial rate of change d({})/dt = {}", dy)):
        bad = ~np.isfinite(arr)
        if bad.any():
            k = int(np.argmax(bad))
            msg = (
                f"{what.format(labels[k], arr[k])} at t = {t0:.6g} s is not finite "
                f"({int(bad.sum())} of {arr.size} entries): check the parameters"
            )
            raise SimulationError(msg, t0, labels[k], None)


def solver_method(sw: Swimmer, t0: float) -> str:
    """:func:`anguilliform.numerics.policy.solver_method` with a failed stiffness estimate turned
    into a SimulationError."""
    try:
        with np.errstate(all="ignore"):
            return policy.solver_method(sw)
    except (np.linalg.LinAlgError, ValueError) as exc:
        msg = (
            f"simulation.method = 'auto': the stiffness estimate at t = {t0:.6g} s failed ({exc}); "
            "the Jacobian is not finite: check body.young_modulus, body.damping and the masses"
        )
        raise SimulationError(msg, t0, "Jacobian", None) from None


def with_method_tolerances(sw: Swimmer, method: str) -> Swimmer:
    """``sw``, or a swimmer of the same configuration with the tolerances a run with ``method``
    uses (:func:`anguilliform.numerics.policy.solver_tolerances`: the accuracy level's entry for
    the method where the budget allows one and no tolerance was given)."""
    if method not in ("dopri5", "rkc", "rosw", "ark4"):  # solve_ivp methods: as configured
        return sw
    rtol, atol = policy.solver_tolerances(sw, method)
    sim = sw.config.simulation
    if (rtol, atol) == (sim.rtol, sim.atol):
        return sw
    return Swimmer.from_config(
        sw.config.replace({"simulation.rtol": rtol, "simulation.atol": atol})
    )


def diagnose(
    sw: Swimmer, fun: Callable, method: str, t0: float, t1: float, y0: np.ndarray, sol: Any,
    good: np.ndarray, signals: Signals,
) -> SimulationError:  # fmt: skip
    """Rerun the failed segment t0 -> t1 (s) from y0 with the solve_ivp ``method``, recording the
    first non-finite state or derivative; ``sol`` is the failed segment, ``good`` its finite
    samples."""
    from scipy.integrate import solve_ivp

    labels = state_labels(sw)
    found: dict[str, Any] = {}
    count = [0]
    # a bounded rerun: with absurd (finite) parameters solve_ivp's Python loop could take hours
    max_fev = min(12 * sw.config.simulation.max_steps, _DIAGNOSIS_FEV)

    def watch(t: float, y: np.ndarray) -> np.ndarray:
        count[0] += 1
        if signals.signum or count[0] > max_fev:  # the diagnosis gives up rather than hang
            raise Abort(FAILED, "diagnosis stopped", t)
        dy = fun(t, y)
        if not found:
            for name, arr in (("state", y), ("rate of change of", dy)):
                bad = ~np.isfinite(arr)
                if bad.any():
                    found.update(t=t, what=f"{name} {labels[int(np.argmax(bad))]}")
                    break
        return dy

    sim = sw.config.simulation
    try:
        with np.errstate(all="ignore"):
            solve_ivp(watch, (t0, t1), y0, method=method, rtol=sim.rtol, atol=sw.atol_vector(),
                      max_step=sim.max_step)  # fmt: skip
    except Abort:
        pass
    if found:
        t, what = found["t"], found["what"]
        msg = f"non-finite value at t = {t:.6g} s: {what} (integrating {t0:.6g} s -> {t1:.6g} s)"
    else:
        bad_t = sol.t[int(np.argmin(good))] if not good.all() else (sol.t[-1] if sol.t.size else t0)
        t, what = float(bad_t), "solver"
        msg = f"solver failed at t ~ {t:.6g} s ({sol.message}); no non-finite value was seen"
    return SimulationError(msg, float(t), what, None)
