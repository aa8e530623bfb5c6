"""Benchmark suite (not part of the test run):
`python benchmarks/run.py [--quick] [--no-elastica] [--no-startup] [--no-sweep]`;
`python benchmarks/run.py --elastica-only [--methods auto,rosw,rkc] [--repeats 3]` runs only the
PyElastica comparison (benchmarks/elastica_rod.py) and writes benchmarks/results/elastica.json.

Prints a table and writes benchmarks/results/benchmarks.json and scaling.png. Every timing is the
median of several runs in one process after a warm-up (JIT cache loaded), wall time per simulated
second. The scaling table runs the methods side by side in the same process, their repeats
interleaved: the previous 'auto' choice (dopri5 / rkc) and 'rosw'. The sweep throughput compares this tree with the branch point
on main (``git archive``), same spec, same process count.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from anguilliform import load_config, simulate
from anguilliform.model import Swimmer
from anguilliform.numerics.policy import solver_method

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))  # elastica_rod (imported only when the comparison runs)
OUT = HERE / "results"


def old_auto(preset: str, n: int) -> str:
    """The 'auto' rule before issue 15: rkc above 3000/s (prescribed) or 10000/s (muscle)."""
    sw = Swimmer.from_config(load_config(preset, {"simulation.n_links": n}))
    ev = sw.spectrum()
    rho = float(np.abs(ev).max())
    limit = 3000.0 if preset == "prescribed" else 10000.0
    return "rkc" if rho > limit and float(np.abs(ev.imag).max()) < 0.05 * rho else "dopri5"


def per_sim_second(preset: str, over: dict, repeats: int = 5) -> dict:
    cfg = load_config(preset, {"simulation.stop": "t_end", **over})
    simulate(
        load_config(preset, {**over, "simulation.t_end": 1.0, "simulation.stop": "t_end"})
    )  # warm
    walls, res = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = simulate(cfg)
        walls.append(time.perf_counter() - t0)
    m = res.metrics()
    return {
        "preset": preset, **over, "method": res.dataset.attrs["method"], "nfev": res.nfev,
        "wall_per_sim_s": statistics.median(walls) / cfg.simulation.t_end,
        "runs": [w / cfg.simulation.t_end for w in walls], "swim_speed": m["swim_speed"],
    }  # fmt: skip


def fluid_cost(repeats: int, resistive: dict | None = None) -> dict:
    """Control, N = 21, 5 s: Lighthill's combined fluid (docs/fluid.md) against Taylor's alone."""
    over = {"simulation.t_end": 5.0}
    res = resistive or per_sim_second("control", over, repeats)
    comb = per_sim_second("control", {**over, "fluid.model": "combined"}, repeats)
    return {
        "resistive": res, "combined": comb,
        "ratio_wall": comb["wall_per_sim_s"] / res["wall_per_sim_s"],
        "ratio_per_rhs": (comb["wall_per_sim_s"] / comb["nfev"]) / (res["wall_per_sim_s"] / res["nfev"]),
    }  # fmt: skip


def fluid_cost_line(f: dict) -> str:
    c = f["combined"]
    return (
        f"{'control, N = 21, fluid combined':34s} {c['wall_per_sim_s']:18.4f}  {c['method']}, "
        f"{f['ratio_wall']:.2f}x resistive (per rhs call {f['ratio_per_rhs']:.2f}x)"
    )


def startup() -> dict:
    """Import + first run with an empty JIT cache; whole CLI process with a warm cache."""
    code = (
        "import time; t=time.perf_counter(); from anguilliform import load_config, simulate; "
        "simulate(load_config('control', {'simulation.t_end': 1.0, 'simulation.stop': 't_end'})); "
        "print(time.perf_counter()-t)"
    )
    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "NUMBA_CACHE_DIR": d}
        cold = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout.split()[-1])  # fmt: skip
    exe = Path(sys.executable).with_name("anguilliform")
    warm = []
    with tempfile.TemporaryDirectory() as d:
        for _ in range(5):
            t0 = time.perf_counter()
            subprocess.run([str(exe), "run", "control", "--t-end", "1", "-o", f"{d}/c.nc", "--json",
                            "--no-plot"], check=True, capture_output=True)  # fmt: skip
            warm.append(time.perf_counter() - t0)
    return {
        "cold_import_and_first_run_s": cold,
        "warm_cli_run_control_t1_s": statistics.median(warm),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    ap.add_argument("--no-elastica", action="store_true", help="skip the PyElastica comparison")
    ap.add_argument(
        "--fluid-only", action="store_true", help="only the combined/resistive cost ratio"
    )
    ap.add_argument("--no-startup", action="store_true", help="skip the cold/warm start timings")
    ap.add_argument("--no-sweep", action="store_true", help="skip the sweep throughput")
    ap.add_argument("--sweep-only", action="store_true", help="only the sweep throughput")
    ap.add_argument("--sweep-base", action="append", help="commit(s) to compare the sweep with")
    ap.add_argument("--sweep-points", type=int, default=12, help="points of the timed sweep")
    ap.add_argument("--sweep-first", action="store_true",
                    help="time the first sweep of a fresh process (no warm-up sweep in it)")  # fmt: skip
    ap.add_argument(
        "--elastica-only", action="store_true",
        help="only the PyElastica comparison (writes results/elastica.json)",
    )  # fmt: skip
    ap.add_argument(
        "--methods", type=lambda v: v.split(","), default=["auto", "rosw", "rkc"],
        help="comma-separated simulation.method values timed against PyElastica",
    )  # fmt: skip
    ap.add_argument("--repeats", type=int, default=3, help="repeats of the PyElastica comparison")
    ap.add_argument("--sweep-rounds", type=int, default=1,
                    help="times the trees of the sweep comparison alternate")  # fmt: skip
    args = ap.parse_args()
    OUT.mkdir(exist_ok=True)
    rep = 2 if args.quick else 5
    if args.fluid_only:
        print(fluid_cost_line(fluid_cost(rep)))
        return
    if args.elastica_only:
        import elastica_rod

        elastica_rod.report(elastica_rod.compare(args.methods, args.repeats))
        return
    if args.sweep_only:
        sw = sweep_throughput(2, args.sweep_points, args.sweep_base, args.sweep_rounds,
                              args.sweep_first)  # fmt: skip
        print(json.dumps(sw, indent=1))
        return
    results: dict = {"machine": os.uname().nodename, "cores": os.cpu_count()}
    results["control_N21"] = per_sim_second("control", {"simulation.t_end": 5.0}, rep)
    results["fluid_cost"] = fluid_cost(rep, results["control_N21"])
    results["prescribed_N100"] = per_sim_second(
        "prescribed", {"simulation.n_links": 100, "simulation.t_end": 2.0}, rep
    )
    ref = simulate(load_config("prescribed", {"simulation.n_links": 100, "simulation.t_end": 2.0,
                                              "simulation.method": "dopri5", "simulation.rtol": 1e-10,
                                              "simulation.atol": 1e-13}))  # fmt: skip
    v_ref = ref.metrics()["swim_speed"]
    results["prescribed_N100"]["reference_swim_speed"] = v_ref
    results["prescribed_N100"]["swim_speed_rel_error"] = (
        results["prescribed_N100"]["swim_speed"] / v_ref - 1
    )
    if not args.no_elastica:
        try:
            import elastica_rod

            e = elastica_rod.compare(args.methods, 1 if args.quick else args.repeats)
            results["pyelastica_N100"] = e
            results["speedup_vs_pyelastica"] = e["ratio"].get("auto")
        except ImportError:
            results["pyelastica_N100"] = "not installed (pip install -e '.[bench]')"
    sizes = [21, 50, 100, 200] if not args.quick else [21, 50]
    scaling = []
    for n in sizes:
        for preset in ("prescribed", "control"):
            rho = Swimmer.from_config(
                load_config(preset, {"simulation.n_links": n})
            ).stiffness_estimate()
            auto = solver_method(
                Swimmer.from_config(load_config(preset, {"simulation.n_links": n}))
            )
            row = {"n_links": n, "preset": preset, "spectral_radius": rho, "auto": auto}
            methods = {"old": old_auto(preset, n), "rosw": "rosw"}
            over = {"simulation.n_links": n, "simulation.t_end": 2.0}
            walls: dict[str, list[float]] = {k: [] for k in methods}
            for method in methods.values():  # warm-up
                simulate(load_config(preset, {**over, "simulation.t_end": 1.0,
                                              "simulation.method": method}))  # fmt: skip
            for _ in range(1 if args.quick else 3):  # interleaved: both see the same load drift
                for label, method in methods.items():
                    cfg = load_config(preset, {**over, "simulation.method": method})
                    t0 = time.perf_counter()
                    res = simulate(cfg)
                    walls[label].append((time.perf_counter() - t0) / 2.0)
                    row[label] = {"method": method, "nfev_per_s": res.nfev / 2.0,
                                  "swim_speed": res.metrics()["swim_speed"]}  # fmt: skip
            for label in methods:
                row[label]["wall_per_sim_s"] = statistics.median(walls[label])
                row[label]["runs"] = walls[label]
            row["wall_per_sim_s"] = row["rosw" if auto == "rosw" else "old"]["wall_per_sim_s"]
            scaling.append(row)
            print(row, flush=True)
    results["scaling"] = scaling
    for preset in ("prescribed", "control"):
        rows = {r["n_links"]: r for r in scaling if r["preset"] == preset}
        if 50 in rows and 200 in rows:
            for label in ("old", "rosw"):
                w50, w200 = rows[50][label]["wall_per_sim_s"], rows[200][label]["wall_per_sim_s"]
                results[f"exponent_50_200_{preset}_{label}"] = float(np.log(w200 / w50) / np.log(4))
            results[f"exponent_50_200_{preset}_auto"] = float(
                np.log(rows[200]["wall_per_sim_s"] / rows[50]["wall_per_sim_s"]) / np.log(4)
            )
    if not args.no_sweep:
        results["sweep"] = sweep_throughput(2, 6 if args.quick else args.sweep_points,
                                            args.sweep_base, args.sweep_rounds)  # fmt: skip
    if args.no_startup:
        (OUT / "benchmarks.json").write_text(json.dumps(results, indent=1, default=float))
        _plot(scaling)
        _report(results, scaling)
        return
    results["startup"] = startup()
    (OUT / "benchmarks.json").write_text(json.dumps(results, indent=1, default=float))
    _plot(scaling)
    _report(results, scaling)


def _report(results: dict, scaling: list[dict]) -> None:
    print(f"{'case':34s} {'s per simulated s':>18s}  notes")
    c = results["control_N21"]
    print(
        f"{'control, N = 21':34s} {c['wall_per_sim_s']:18.4f}  {c['method']}, {c['nfev'] / 5:.0f} rhs/s"
    )
    print(fluid_cost_line(results["fluid_cost"]))
    p = results["prescribed_N100"]
    print(
        f"{'prescribed, N = 100':34s} {p['wall_per_sim_s']:18.4f}  {p['method']}, speed error vs converged {p['swim_speed_rel_error']:+.1e}"
    )
    if isinstance(results.get("pyelastica_N100"), dict):
        import elastica_rod

        elastica_rod.report(results["pyelastica_N100"])
    for row in scaling:
        o, w = row["old"], row["rosw"]
        print(
            f"{row['preset'] + ', N = ' + str(row['n_links']):34s} {o['wall_per_sim_s']:9.4f} {o['method']:>6s} {w['wall_per_sim_s']:9.4f} rosw  (auto: {row['auto']}; rhs/s {o['nfev_per_s']:.0f} / {w['nfev_per_s']:.0f}; rho {row['spectral_radius']:.3g}/s)"
        )
    for k, v in results.items():
        if k.startswith("exponent"):
            print(f"{k:34s} {v:18.2f}")
    if "sweep" in results:
        sw = results["sweep"]
        print(
            f"{'sweep, 5-s control runs, 2 procs':34s} {sw['new_runs_per_min']:12.0f} runs/min (branch point: {sw['base_runs_per_min']:.0f})"
        )
    if "startup" in results:
        s = results["startup"]
        print(
            f"{'cold JIT: import + first run':34s} {s['cold_import_and_first_run_s']:18.2f}  s (wall)"
        )
        print(
            f"{'warm: anguilliform run control -t 1':34s} {s['warm_cli_run_control_t1_s']:18.2f}  s (wall, whole process)"
        )
    print(f"wrote {OUT / 'benchmarks.json'} and {OUT / 'scaling.png'}")


_SWEEP = """
import json, resource, sys, tempfile, time
from pathlib import Path
from anguilliform.experiments.sweep import SweepSpec, run_sweep
spec = SweepSpec(name="bench", base="control", design="grid",
                 parameters={"body.damping": {"values": list(range(30, 30 + {points}))}},
                 fixed={"simulation.t_end": 5.0, "simulation.stop": "t_end"})

def cpu():
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime

with tempfile.TemporaryDirectory() as d:
    if {warm}:
        run_sweep(SweepSpec(name="w", base="control", design="grid",
                            parameters={"body.damping": {"values": [50.0, 51.0]}},
                            fixed={"simulation.t_end": 1.0, "simulation.stop": "t_end"}),
                  Path(d) / "warm", jobs={jobs}, progress=False)
    c0, t0 = cpu(), time.perf_counter()
    out = run_sweep(spec, Path(d) / "s", jobs={jobs}, progress=False)
    wall, cpu_s = time.perf_counter() - t0, cpu() - c0
    rows = [json.loads(line) for line in (Path(d) / "s" / "journal.jsonl").read_text().splitlines()]
    print(json.dumps({"wall": wall, "cpu": cpu_s, "point_walls": [r["wall_time_s"] for r in rows],
                      **out}))
"""


def sweep_throughput(jobs: int, points: int, bases: list[str] | None = None,
                     rounds: int = 1, first: bool = False) -> dict:  # fmt: skip
    """Runs per minute of the sweep engine (5-s control runs, ``jobs`` processes), this tree and
    earlier commits (default: the branch point on main), alternating ``rounds`` times (the same
    spec; worker start-up included; each earlier tree compiles into its own JIT cache during the
    warm-up sweep, which is not timed). ``base_runs_per_min`` is the first of ``bases``, the
    median over the rounds. ``point_s``: the median wall time of one point inside its worker
    (``run_point``: configuration, ``simulate``, metrics); ``outside_points``: the share of the
    sweep's process time (``jobs`` × wall) spent outside the points (worker start-up: interpreter,
    imports, JIT cache; the pool; the journal; the results table). ``cpu_s_per_run``: the process
    CPU time (user + system) of the sweep process and its workers during the timed sweep, per run
    (less inflated than wall time by a shared machine). ``first``: the timed sweep is the first of
    its process (no warm-up sweep in it; the JIT disk cache is filled by an earlier untimed
    process), as one ``anguilliform sweep`` command runs it."""
    code = (_SWEEP.replace("{points}", str(points)).replace("{jobs}", str(jobs))
            .replace("{warm}", str(not first)))  # fmt: skip
    root = HERE.parent
    if not bases:
        bases = [subprocess.run(["git", "merge-base", "HEAD", "main"], cwd=root,
                                capture_output=True, text=True, check=True).stdout.strip()]  # fmt: skip
    out: dict = {"jobs": jobs, "points": points, "base_commit": bases[0], "first": first,
                 "commits": {}, "cpu_s_per_run": {}, "point_s": {}, "outside_points": {},
                 "load": []}  # fmt: skip
    with tempfile.TemporaryDirectory() as d:
        trees = []
        for k, base in enumerate(bases):
            arch = subprocess.run(["git", "archive", base, "src"], cwd=root, capture_output=True,
                                  check=True).stdout  # fmt: skip
            (Path(d) / str(k)).mkdir()
            subprocess.run(["tar", "-x", "-C", str(Path(d) / str(k))], input=arch, check=True)
            trees.append((base, Path(d) / str(k) / "src"))
        if first:  # fill each tree's JIT disk cache in an untimed process
            for _, path in [*trees, ("new", root / "src")]:
                env = {**os.environ, "PYTHONPATH": str(path)}
                subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                               check=True)  # fmt: skip
        for _ in range(rounds):
            for label, path in [*trees, ("new", root / "src")]:
                env = {**os.environ, "PYTHONPATH": str(path)}
                r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                   text=True, check=True)  # fmt: skip
                rec = json.loads(r.stdout.strip().splitlines()[-1])
                rate = 60.0 * rec["ok"] / rec["wall"]
                out["commits"].setdefault(label, []).append(rate)
                out["cpu_s_per_run"].setdefault(label, []).append(rec["cpu"] / rec["ok"])
                out["point_s"].setdefault(label, []).append(statistics.median(rec["point_walls"]))
                inside = sum(rec["point_walls"]) / (jobs * rec["wall"])
                out["outside_points"].setdefault(label, []).append(1.0 - inside)
                out["load"].append(os.getloadavg()[0])
                print(f"sweep throughput {label}: {rate:.1f} runs/min, "
                      f"{1e3 * rec['cpu'] / rec['ok']:.0f} ms CPU per run, point "
                      f"{out['point_s'][label][-1]:.3f} s, {100 * (1 - inside):.0f} % outside "
                      f"the points (load {os.getloadavg()[0]:.2f})", flush=True)  # fmt: skip
    out["base_runs_per_min"] = statistics.median(out["commits"][bases[0]])
    out["new_runs_per_min"] = statistics.median(out["commits"]["new"])
    out["base_cpu_s_per_run"] = statistics.median(out["cpu_s_per_run"][bases[0]])
    out["new_cpu_s_per_run"] = statistics.median(out["cpu_s_per_run"]["new"])
    return out


def _plot(scaling: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for preset, color in (("prescribed", "C0"), ("control", "C1")):
        rows = [r for r in scaling if r["preset"] == preset]
        n = np.array([r["n_links"] for r in rows])
        for label, style in (("old", "s:"), ("rosw", "o-")):
            w = np.array([r[label]["wall_per_sim_s"] for r in rows])
            name = "dopri5/rkc (old auto)" if label == "old" else "rosw"
            ax.loglog(n, w, style, color=color, label=f"{preset}, {name}")
    ref = np.array([21, 200])
    ax.loglog(ref, 0.004 * (ref / 21), "k--", lw=0.8, label="∝ N")
    ax.loglog(ref, 0.01 * (ref / 21) ** 2, "k:", lw=0.8, label="∝ N²")
    ax.set_xlabel("number of links N")
    ax.set_ylabel("wall time per simulated second (s)")
    ax.legend(fontsize=7)
    ax.set_title("cost against N (shared 2-core machine, same process)", fontsize=9)
    fig.tight_layout()
    fig.savefig(OUT / "scaling.png", dpi=110)


if __name__ == "__main__":
    main()
