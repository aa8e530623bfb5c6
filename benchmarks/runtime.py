"""Whole-run cost of one case in a fresh process (not part of the test run), for comparing source
trees interleaved: `PYTHONPATH=TREE/src python benchmarks/runtime.py PRESET N T_END REPS`.

One untimed warm-up run (JIT cache loaded), then REPS timed runs of ``simulate`` with
``stop = "t_end"``; prints the median and the minimum of the wall time in s per simulated s, the
median of the process CPU time (``time.process_time``, less inflated by a shared machine), the
method and the rhs calls (equal rhs calls across trees: the same steps).
"""

from __future__ import annotations

import statistics
import sys
import time

from anguilliform import load_config, simulate

preset, n, t_end, reps = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
cfg = load_config(
    preset, {"simulation.n_links": n, "simulation.t_end": t_end, "simulation.stop": "t_end"}
)
simulate(cfg)
ts, cpu = [], []
for _ in range(reps):
    t0, c0 = time.perf_counter(), time.process_time()
    r = simulate(cfg)
    ts.append(time.perf_counter() - t0)
    cpu.append(time.process_time() - c0)
print(
    f"{preset} N={n} T={t_end}: median {statistics.median(ts) / t_end:.4f} s/s "
    f"min {min(ts) / t_end:.4f} cpu {statistics.median(cpu) / t_end:.4f} s/s "
    f"method {r.dataset.attrs['method']} nfev {r.dataset.attrs['nfev']}"
)
