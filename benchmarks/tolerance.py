"""Cost and accuracy against the solver tolerances (not part of the test run):
`python benchmarks/tolerance.py [PRESET] [N] [T_END]`.

Runs the preset (default control, N = 100, 5 s, `stop = "t_end"`, `method = "auto"`) at several
(atol, rtol) pairs, the first a tight reference, and prints for each the wall time per simulated
second, the right-hand-side calls and the largest relative deviation of five metrics from the
reference: what a looser tolerance buys and costs (docs/performance.md, "What sets the step").
"""

from __future__ import annotations

import argparse
import json
import time

from anguilliform import load_config, simulate

PAIRS = [(1e-11, 1e-8), (1e-9, 1e-6), (1e-8, 1e-6), (1e-7, 1e-6), (1e-6, 1e-6), (1e-9, 1e-5)]
KEYS = [
    "swim_speed",
    "wave_speed_ratio",
    "curvature_wave_speed",
    "tail_amplitude",
    "head_amplitude",
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", nargs="?", default="control")
    ap.add_argument("n", nargs="?", type=int, default=100)
    ap.add_argument("t_end", nargs="?", type=float, default=5.0)
    a = ap.parse_args()
    base = {"simulation.n_links": a.n, "simulation.t_end": a.t_end, "simulation.stop": "t_end"}
    simulate(load_config(a.preset, {**base, "simulation.t_end": 1.0}))  # JIT cache loaded
    ref = None
    for atol, rtol in PAIRS:
        cfg = load_config(a.preset, {**base, "simulation.atol": atol, "simulation.rtol": rtol})
        t0 = time.perf_counter()
        res = simulate(cfg)
        wall = (time.perf_counter() - t0) / a.t_end
        m = res.metrics()
        ref = ref or m
        dev = max(abs(m[k] - ref[k]) / abs(ref[k]) for k in KEYS)
        print(json.dumps({"atol": atol, "rtol": rtol, "method": res.dataset.attrs["method"],
                          "wall_per_sim_s": round(wall, 4), "nfev": int(res.dataset.attrs["nfev"]),
                          "max_rel_dev": float(f"{dev:.2g}")}))  # fmt: skip


if __name__ == "__main__":
    main()
