"""One sweep point in a worker (:func:`run_point`), and the kernels a point needs loaded in the
parent before the workers fork (:func:`load_kernels`)."""

from __future__ import annotations

import time
from typing import Any

from ...config import load_config

__all__ = ["load_kernels", "run_point"]


def run_point(base: str, overrides: dict[str, Any], keep: str | None = None) -> dict[str, Any]:
    """Run one point; never raises for a model failure (the error is the row's message). Its
    metrics are those of ``simulate``; a run not kept (``keep`` None) skips the per-joint arrays
    of its dataset (:func:`~anguilliform.driver.simulate_metrics`)."""
    from ...driver import simulate, simulate_metrics

    t0 = time.perf_counter()
    try:
        cfg = load_config(base, overrides)
        if keep is None:
            metrics = simulate_metrics(cfg)
        else:
            metrics = simulate(cfg, output=keep).metrics()
        return {
            "status": "ok",
            "error": "",
            "metrics": metrics,
            "wall_time_s": time.perf_counter() - t0,
        }
    except Exception as exc:
        return {
            "status": "failed",
            "error": f"{type(exc).__name__}: {exc}",
            "metrics": {},
            "wall_time_s": time.perf_counter() - t0,
        }


def load_kernels(base: str, overrides: dict[str, Any]) -> bool:
    """Load (or compile) the compiled kernels of a point in this process: a one-cycle run of
    its configuration, nothing written, nothing kept. Returns whether the run finished.

    Called before the workers fork, so that every worker inherits the loaded kernels and numba's
    initialised typing and target contexts instead of building them at its first point (≈ 1 s of
    CPU per worker, docs/performance.md "Batch throughput"). Every configuration of a drive and
    method compiles to the same specialisation (docs/architecture.md), so one run covers every
    point that runs with the same method; a point with another method loads its own in its worker.
    It only saves time: a configuration or a run that fails here is left to the points to report.
    """
    from ...driver import simulate

    try:
        cfg = load_config(base, overrides)
        one_cycle = {"simulation.t_end": 1.0 / cfg.frequency, "simulation.stop": "t_end"}
        simulate(cfg.replace(one_cycle), handle_signals=False)
    except Exception:  # the points run (and report) the same configuration themselves
        return False
    return True
