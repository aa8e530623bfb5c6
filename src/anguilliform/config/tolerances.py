"""The solver tolerances that ``simulation.accuracy`` names: the error budgets, the (rtol, atol)
per level and drive, and the looser entries per method (docs/performance.md, "Error budget")."""

from __future__ import annotations

#: The error budget each ``simulation.accuracy`` level names: the largest error of a headline metric
#: (relative; phase lags half of it in cycles, heading drift in rad/cycle), against a converged run.
ACCURACY_BUDGETS: dict[str, float] = {"publication": 2e-5, "default": 2e-4, "exploration": 2e-3}

#: (rtol, atol) per accuracy level and drive: the loosest candidate (atol = 1e-3 rtol) at which
#: every headline metric of every preset of that drive, at N = 21 and N = 100 with the method
#: ``auto`` picks (dopri5; ark4, rkc for the CPG, dopri5 for stiff and no_damping), stays within
#: the level's budget against rtol 1e-10, and so does every tighter candidate: the minimum over N
#: and methods, since the method is picked in the driver (``python benchmarks/error_budget.py``,
#: benchmarks/results/error_budget.json; docs/performance.md, "Error budget"). Limiting: muscle
#: 1e-6 by stiff and no_damping at N = 100 (dopri5), CPG 1e-6 by cpg_feedback at N = 21, prescribed
#: 3e-4 by prescribed at N = 100. An explicit ``simulation.rtol`` or ``simulation.atol`` (file,
#: ``--set``, ``replace``) overrides its entry, each key on its own.
TOLERANCES: dict[str, dict[str, tuple[float, float]]] = {
    "publication": {"muscle": (3e-7, 3e-10), "prescribed": (3e-5, 3e-8), "cpg": (3e-7, 3e-10)},
    "default": {"muscle": (1e-6, 1e-9), "prescribed": (3e-4, 3e-7), "cpg": (1e-6, 1e-9)},
    "exploration": {"muscle": (1e-5, 1e-8), "prescribed": (1e-3, 1e-6), "cpg": (1e-3, 1e-6)},
}
DEFAULT_RTOL, DEFAULT_ATOL = TOLERANCES["default"]["muscle"]  # of a section built on its own

#: Per level, drive and method, the looser (rtol, atol) a run uses instead of its
#: :data:`TOLERANCES` entry where the budget allows it for that method: the driver applies it after
#: choosing the method (``numerics.policy.solver_tolerances``), only where neither
#: ``simulation.rtol`` nor ``simulation.atol`` was given. ark4 on the muscle drive at 3e-6: every
#: muscle preset that 'auto' runs with ark4 stays within the default budget at 3e-6 and 1e-6, at
#: N = 50 (worst no_fluid, 0.14 of it) and N = 100 (0.03); at 1e-5 no_fluid fails at N = 50 (1.1).
#: dopri5 keeps the drive's 1e-6: the undamped bodies it integrates at N = 100 (stiff,
#: no_damping) fail at 3e-6 (docs/performance.md,
#: "Error budget" and "Per-method tolerance, and the step counts").
METHOD_TOLERANCES: dict[str, dict[tuple[str, str], tuple[float, float]]] = {
    "default": {("muscle", "ark4"): (3e-6, 3e-9)},
}
