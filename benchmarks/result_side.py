"""CPU time of the result side of a run (the per-joint analysis and the metrics) on one fixed
integration output: ``python benchmarks/result_side.py [PRESET] [--t-end 5] [--repeats 15]``.

Runs the preset once (``stop = "t_end"``), then alternates, ``repeats`` times, the analysis as it
is and the analysis with numpy's own ``np.polyfit`` and ``np.corrcoef`` swapped back in for
``analysis.passage.line_slope`` and ``correlation`` (the same values to the bit: checked here), and
prints the medians of process CPU time per run (ms) and their ratio. With ``--profile`` it prints
the cProfile of ten metric computations instead.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time
from collections.abc import Callable
from contextlib import contextmanager

import numpy as np

from anguilliform import load_config, simulate
from anguilliform.analysis import passage, waves
from anguilliform.analysis.metrics import RunAnalysis, compute_metrics, per_joint_arrays


@contextmanager
def numpy_fits():
    """The analysis with np.polyfit and np.corrcoef (the code before line_slope/correlation)."""
    saved = passage.line_slope, passage.correlation, waves.line_slope
    slope = lambda x, y: np.polyfit(x, y, 1)[0]
    passage.line_slope = waves.line_slope = slope
    passage.correlation = lambda x, y: float(np.corrcoef(x, y)[0, 1])
    try:
        yield
    finally:
        passage.line_slope, passage.correlation, waves.line_slope = saved


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", nargs="?", default="control")
    ap.add_argument("--t-end", type=float, default=5.0)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--profile", action="store_true")
    a = ap.parse_args()
    cfg = load_config(a.preset, {"simulation.t_end": a.t_end, "simulation.stop": "t_end"})
    ds = simulate(cfg).dataset

    def result_side() -> dict:
        analysis = RunAnalysis(ds, cfg)
        per_joint_arrays(ds, cfg, analysis=analysis)
        return compute_metrics(ds, cfg, analysis=analysis)

    if a.profile:
        pr = cProfile.Profile()
        pr.enable()
        for _ in range(10):
            result_side()
        pr.disable()
        pstats.Stats(pr).sort_stats("cumulative").print_stats(30)
        return

    def cpu(f: Callable[[], dict]) -> tuple[float, dict]:
        t0 = time.process_time()
        m = f()
        return time.process_time() - t0, m

    new, old = [], []
    for _ in range(a.repeats):
        t, m_new = cpu(result_side)
        new.append(t)
        with numpy_fits():
            t, m_old = cpu(result_side)
        old.append(t)
    assert m_new == m_old, "the metrics differ"
    mo, mn = 1e3 * statistics.median(old), 1e3 * statistics.median(new)
    print(f"{a.preset}, {a.t_end:g} s: numpy fits {mo:.2f} ms, line_slope/correlation {mn:.2f} ms "
          f"(CPU medians of {a.repeats}, alternating): {mn / mo:.3f}; metrics equal")  # fmt: skip


if __name__ == "__main__":
    main()
