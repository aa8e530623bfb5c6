"""Where the time of one sweep point goes: ``python benchmarks/sweep_point.py [--points 15]
[--first] [--profile]``.

A point is ``experiments.sweep.run.run_point`` on the 5-s control run at N = 21 (the points of
``benchmarks/run.py --sweep-only``, ``body.damping`` 30, 31, ...). After three untimed points it
runs ``--points`` more and prints the median process CPU time of a point and the mean CPU time per
point of each phase (each function timed where the driver calls it; nested phases are inside
their parents: the compiled call inside the integration, the dataset and the metrics inside the
result). With ``--first``: the CPU and wall time of the first point in a worker forked after the
sweep engine's imports (as ``run_sweep``'s pool forks it), with and without the parent having
loaded the kernels first (``load_kernels``). With ``--profile``: cProfile of the points instead.
With ``--result``: the result side of one fixed integration output as ``simulate`` makes it and
as ``simulate_metrics`` does (no per-joint arrays), alternating 21 times in this process (CPU
medians; the metrics compared with ``==``). With ``--parent``: the sweep's parent, the 24-point sweep of ``benchmarks/run.py`` after a warm-up
sweep, under cProfile (process time: the parent's own CPU, the workers not included), and the CPU
time of rewriting its ``results.nc`` alone (median of 7).
Works on any tree (``PYTHONPATH=TREE/src``); phases a tree lacks are not shown.
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import importlib
import os
import pstats
import statistics
import sys
import time

BASE = "control"
FIXED = {"simulation.t_end": 5.0, "simulation.stop": "t_end"}

# (module, attribute, label): functions as the module that calls them sees them
PHASES = [
    ("anguilliform.experiments.sweep.run", "load_config", "load_config"),
    ("anguilliform.driver.simulation", "make_plan", "plan (segments, method choice)"),
    ("anguilliform.driver.simulation", "integrate", "integration (Python and compiled)"),
    ("anguilliform.numerics.drive", "dopri5_segments", "  compiled dopri5_segments"),
    ("anguilliform.driver.batched", "eval_layout", "  eval_layout"),
    ("anguilliform.driver.simulation", "make_result", "result"),
    ("anguilliform.driver.result", "build_dataset", "  build_dataset"),
    ("anguilliform.driver.result", "per_joint_arrays", "  per_joint_arrays"),
    ("anguilliform.driver.result", "compute_metrics", "  compute_metrics"),
    ("anguilliform.analysis.metrics", "wave_speed_ratio_variants", "    the ten ratio variants"),
]


def _instrument(acc: dict) -> None:
    for mod_name, attr, label in PHASES:
        mod = importlib.import_module(mod_name)
        f = getattr(mod, attr, None)
        if f is None:
            continue

        def timed(*a, _f=f, _label=label, **k):
            t = time.process_time()
            try:
                return _f(*a, **k)
            finally:
                acc[_label] += time.process_time() - t

        setattr(mod, attr, timed)


def _points(n: int, start: float = 30.0) -> list[float]:
    from anguilliform.experiments.sweep.run import run_point

    cpu = []
    for i in range(n):
        t = time.process_time()
        row = run_point(BASE, {**FIXED, "body.damping": start + i})
        cpu.append(time.process_time() - t)
        assert row["status"] == "ok", row["error"]
    return cpu


def phases(n: int, profile: bool) -> None:
    _points(3, 40.0)
    if profile:
        pr = cProfile.Profile()
        pr.enable()
        _points(n)
        pr.disable()
        pstats.Stats(pr).sort_stats("cumulative").print_stats(45)
        return
    acc: dict = collections.defaultdict(float)
    _instrument(acc)
    cpu = _points(n)
    print(
        f"{'sweep point (run_point)':38s} {1e3 * statistics.median(cpu):7.1f} ms CPU, median of {n}"
    )
    for _, _, label in PHASES:
        if label in acc:
            print(f"{label:38s} {1e3 * acc[label] / n:7.1f} ms CPU per point (mean)")
    print(f"load average {os.getloadavg()[0]:.2f}")


def first_point() -> None:
    import anguilliform.experiments.sweep  # noqa: F401  (the parent's imports before its pool)
    from anguilliform.experiments import _workers

    try:
        from anguilliform.experiments.sweep.run import load_kernels
    except ImportError:
        load_kernels = None
    _workers._warm_datasets()
    for loaded in (False, True):
        if loaded:
            if load_kernels is None:
                print("this tree has no load_kernels")
                return
            t = time.process_time()
            load_kernels(BASE, FIXED)
            print(f"parent: load_kernels {time.process_time() - t:.2f} s CPU")
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:
            c, t = time.process_time(), time.perf_counter()
            _points(1)
            os.write(w, f"{time.process_time() - c} {time.perf_counter() - t}".encode())
            os._exit(0)
        os.waitpid(pid, 0)
        cpu, wall = map(float, os.read(r, 100).split())
        what = "kernels loaded in the parent" if loaded else "nothing loaded in the parent"
        print(f"first point in a forked worker, {what}: {cpu:.2f} s CPU, {wall:.2f} s wall")
    print(f"load average {os.getloadavg()[0]:.2f}")


def result_side() -> None:
    from anguilliform import load_config
    from anguilliform.driver import result as result_mod
    from anguilliform.driver import simulation

    cfg = load_config(BASE, FIXED)
    seen: dict = {}
    make = result_mod.make_result

    def keep(sw, config, T, Y, attrs, complete, per_joint=True):
        seen.update(sw=sw, T=T, Y=Y, attrs=attrs)
        return make(sw, config, T, Y, attrs, complete, per_joint)

    simulation.make_result = keep
    simulation.simulate(cfg)
    simulation.make_result = make
    sw, T, Y, attrs = seen["sw"], seen["T"], seen["Y"], seen["attrs"]
    cpu: dict = {True: [], False: []}
    out = {}
    for _ in range(21):
        for per_joint in (True, False):
            t = time.process_time()
            out[per_joint] = make(sw, cfg, T, Y, attrs, True, per_joint).metrics()
            cpu[per_joint].append(time.process_time() - t)
    assert out[True] == out[False], "the metrics differ"
    full, lean = (1e3 * statistics.median(cpu[k]) for k in (True, False))
    print(f"result side: with the per-joint arrays {full:.1f} ms CPU, without {lean:.1f} ms "
          f"(medians of 21, alternating): {lean / full:.3f}; metrics equal")  # fmt: skip
    print(f"load average {os.getloadavg()[0]:.2f}")


def parent() -> None:
    import tempfile
    from pathlib import Path

    from anguilliform.experiments.sweep import SweepSpec, run_sweep
    from anguilliform.experiments.sweep.journal import Journal

    def spec(name: str, values: list[float], t_end: float) -> SweepSpec:
        fixed = {"simulation.t_end": t_end, "simulation.stop": "t_end"}
        return SweepSpec(name=name, base=BASE, design="grid", fixed=fixed,
                         parameters={"body.damping": {"values": values}})  # fmt: skip

    with tempfile.TemporaryDirectory() as d:
        run_sweep(spec("w", [50.0, 51.0], 1.0), Path(d) / "warm", jobs=2, progress=False)
        pr = cProfile.Profile(time.process_time)
        pr.enable()
        run_sweep(spec("bench", [30.0 + i for i in range(24)], 5.0), Path(d) / "s", jobs=2,
                  progress=False)  # fmt: skip
        pr.disable()
        pstats.Stats(pr).sort_stats("cumulative").print_stats(25)
        journal = Journal(Path(d) / "s")
        cpu = []
        for _ in range(7):
            t = time.process_time()
            journal.write_table(list(journal.rows), {})
            cpu.append(time.process_time() - t)
        print(f"results.nc of 24 rows: {1e3 * statistics.median(cpu):.0f} ms CPU (median of 7)")
    print(f"load average {os.getloadavg()[0]:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=15)
    ap.add_argument("--first", action="store_true")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--parent", action="store_true")
    ap.add_argument("--result", action="store_true")
    a = ap.parse_args()
    if a.result:
        result_side()
    elif a.parent:
        parent()
    elif a.first:
        if not sys.platform.startswith("linux"):
            raise SystemExit("--first forks: Linux only")
        first_point()
    else:
        phases(a.points, a.profile)


if __name__ == "__main__":
    main()
