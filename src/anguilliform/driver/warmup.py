"""Compiling the kernels ahead of the first run: ``anguilliform warmup`` (docs/performance.md,
"First run").

numba compiles the right-hand side and each integrator the first time a process calls it and
keeps the machine code in its on-disk cache; every later process loads it from there. A short run
per method fills the cache with exactly what a run of that method loads later: every
configuration compiles to the same specialisation (docs/architecture.md), so one preset covers
them all.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from ..config import load_config
from .simulation import simulate

__all__ = ["WARMUP_METHODS", "warm_kernels"]

#: The compiled methods 'auto' picks (numerics/policy.py): dopri5 at N = 21 (every preset), ark4
#: for the muscle and prescribed drives above N ~ 35, rkc and rosw for the CPG at large N.
WARMUP_METHODS: tuple[str, ...] = ("dopri5", "ark4", "rkc", "rosw")


def warm_kernels(
    methods: Sequence[str] = WARMUP_METHODS,
    report: Callable[[str, float, BaseException | None], None] | None = None,
) -> dict[str, float | None]:
    """Compile (or load) the kernels of every method in ``methods`` by a 1-s run of the `control`
    preset with it; nothing is written. Returns {method: process CPU time (s) of its run, or None
    if it failed}; a failure does not stop the others. ``report(method, cpu_s, error)`` is called
    after each method."""
    out: dict[str, float | None] = {}
    for method in methods:
        overrides = {
            "simulation.method": method,
            "simulation.t_end": 1.0,
            "simulation.stop": "t_end",
        }
        t0 = time.process_time()
        error: BaseException | None = None
        try:
            simulate(load_config("control", overrides), handle_signals=False)
        except Exception as exc:  # reported, never raised: the cache is only an optimisation
            error = exc
        cpu = time.process_time() - t0
        out[method] = None if error is not None else cpu
        if report is not None:
            report(method, cpu, error)
    return out
