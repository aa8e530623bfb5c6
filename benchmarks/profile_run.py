"""Where the wall time of one run goes (not part of the test run):
`python benchmarks/profile_run.py [PRESET] [N] [T_END] [--repeats R]`.

Wraps the phases of :func:`anguilliform.driver.simulation.simulate` in ``time.perf_counter`` timers (the
planning with its stiffness estimate, the compiled integrator calls, the Python around them, the
dataset, the per-joint analysis and the metrics) and prints their medians over ``R`` runs after a
warm-up (JIT cache loaded). The wrappers cost ~1 us per call.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from anguilliform import load_config, simulate
from anguilliform.driver import result as _results
from anguilliform.driver import simulation as _simulate
from anguilliform.model import swimmer as _swimmer
from anguilliform.numerics import integrate as _integrate

TIMES: dict[str, float] = defaultdict(float)
CALLS: dict[str, int] = defaultdict(int)


def _timed(name: str, fn: Callable) -> Callable:
    def wrapper(*args: Any, **kw: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*args, **kw)
        finally:
            TIMES[name] += time.perf_counter() - t0
            CALLS[name] += 1

    return wrapper


# (module, attribute, label): the phases, outermost first; "compiled" is every call of a compiled
# integrator (or driver) from Python, unboxing of its arguments included
PHASES = [
    (_simulate, "make_plan", "plan (checks, stiffness estimate, segments)"),
    (_swimmer.Swimmer, "kernel_args", "kernel parameters (build_params)"),
    (_simulate, "integrate", "integration (all)"),
    (_integrate, "dopri5", "compiled"),
    (_integrate, "rkc", "compiled"),
    (_integrate, "rosw", "compiled"),
    (_integrate, "ark4", "compiled"),
    (_integrate, "initial_step", "initial step (Python rhs calls)"),
    (_results, "build_dataset", "build_dataset"),
    (_results, "per_joint_arrays", "per-joint analysis"),
    (_results, "_store_metrics", "metrics"),
]
try:  # the multi-segment driver (issue 15), imported by the driver when it runs
    from anguilliform.numerics import drive as _drive

    PHASES.append((_drive, "dopri5_segments", "compiled"))
    if hasattr(_drive, "ark4_segments"):  # ark4's batches (issue 15, fourth session)
        PHASES.append((_drive, "ark4_segments", "compiled"))
except ImportError:  # an older tree
    pass


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("preset", nargs="?", default="control")
    ap.add_argument("n_links", nargs="?", type=int, default=21)
    ap.add_argument("t_end", nargs="?", type=float, default=5.0)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--ab", action="store_true",
                    help="time only: the batched dopri5 or ark4 against the per-segment loop, interleaved")  # fmt: skip
    args = ap.parse_args()
    over = {"simulation.n_links": args.n_links, "simulation.t_end": args.t_end,
            "simulation.stop": "t_end"}  # fmt: skip
    cfg = load_config(args.preset, over)
    simulate(cfg)  # warm-up: JIT cache loaded
    if args.ab:
        _ab(cfg, args.repeats)
        return
    for mod, attr, label in PHASES:
        setattr(mod, attr, _timed(label, getattr(mod, attr)))
    per_run: dict[str, list[float]] = defaultdict(list)
    walls = []
    for _ in range(args.repeats):
        TIMES.clear()
        t0 = time.perf_counter()
        res = simulate(cfg)
        walls.append(time.perf_counter() - t0)
        for k, v in TIMES.items():
            per_run[k].append(v)
    a = res.dataset.attrs
    print(f"{args.preset}, N = {args.n_links}, {args.t_end:g} s: method {a['method']}, "
          f"{a['nfev']} rhs calls, {a['n_segments']} segments; median of {args.repeats}")  # fmt: skip
    print(f"{'whole simulate()':48s} {statistics.median(walls) * 1e3:8.1f} ms")
    for k, v in per_run.items():
        calls = CALLS[k] // args.repeats
        print(f"  {k:46s} {statistics.median(v) * 1e3:8.1f} ms  ({calls} calls per run)")


def _ab(cfg: Any, repeats: int) -> None:
    """Whole-run wall times (s), the batched dopri5 or ark4 and the per-segment loop (``_BATCHED`` empty)
    alternating in one process, so that both see the same machine load."""
    batched = _simulate._BATCHED
    walls: dict[str, list[float]] = {"batched": [], "per-segment": []}
    for _ in range(repeats):
        for label, methods in (("batched", batched), ("per-segment", ())):
            _simulate._BATCHED = methods
            t0 = time.perf_counter()
            simulate(cfg)
            walls[label].append(time.perf_counter() - t0)
    _simulate._BATCHED = batched
    for label, w in walls.items():
        print(
            f"{label:12s} median {statistics.median(w) * 1e3:7.1f} ms  min {min(w) * 1e3:7.1f} ms"
        )


if __name__ == "__main__":
    main()
