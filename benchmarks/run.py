"""Benchmark suite (not part of the test run): `python benchmarks/run.py [--quick] [--no-elastica]`.

Prints a table and writes benchmarks/results/benchmarks.json and scaling.png. Every timing is the
median of several runs in one process after a warm-up (JIT cache loaded), wall time per simulated
second.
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

HERE = Path(__file__).parent
OUT = HERE / "results"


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
    args = ap.parse_args()
    OUT.mkdir(exist_ok=True)
    rep = 2 if args.quick else 5
    if args.fluid_only:
        print(fluid_cost_line(fluid_cost(rep)))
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
            sys.path.insert(0, str(HERE))
            import elastica_rod

            elastica_rod.run(100, 0.01, 1e-4)  # JIT warm-up
            dt, tried = elastica_rod.converged_dt(100)
            runs = [elastica_rod.run(100, 2.0, dt) for _ in range(1 if args.quick else 3)]
            results["pyelastica_N100"] = {
                "dt": dt, "wall_per_sim_s": statistics.median(r["wall_per_sim_s"] for r in runs),
                "swim_speed": runs[-1]["swim_speed"], "dt_search": tried,
            }  # fmt: skip
            results["speedup_vs_pyelastica"] = (
                results["pyelastica_N100"]["wall_per_sim_s"]
                / results["prescribed_N100"]["wall_per_sim_s"]
            )
        except ImportError:
            results["pyelastica_N100"] = "not installed (pip install -e '.[bench]')"
    sizes = [21, 42, 84, 100, 150, 200] if not args.quick else [21, 42, 84]
    scaling = []
    for n in sizes:
        for preset in ("prescribed", "control"):
            r = per_sim_second(
                preset, {"simulation.n_links": n, "simulation.t_end": 2.0}, 1 if args.quick else 3
            )
            rho = Swimmer.from_config(
                load_config(preset, {"simulation.n_links": n})
            ).stiffness_estimate()
            scaling.append({"n_links": n, "preset": preset, "method": r["method"], "nfev_per_s": r["nfev"] / 2.0,
                            "wall_per_sim_s": r["wall_per_sim_s"], "spectral_radius": rho})  # fmt: skip
    results["scaling"] = scaling
    results["startup"] = startup()
    (OUT / "benchmarks.json").write_text(json.dumps(results, indent=1, default=float))
    _plot(scaling)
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
        e = results["pyelastica_N100"]
        print(
            f"{'PyElastica, n_elem = 100':34s} {e['wall_per_sim_s']:18.4f}  dt {e['dt']:.2e}, speed {e['swim_speed']:.4f} BL/s; ratio {results['speedup_vs_pyelastica']:.1f}x"
        )
    for row in scaling:
        print(
            f"{row['preset'] + ', N = ' + str(row['n_links']):34s} {row['wall_per_sim_s']:18.4f}  {row['method']}, {row['nfev_per_s']:.0f} rhs/s, rho {row['spectral_radius']:.3g}/s"
        )
    s = results["startup"]
    print(
        f"{'cold JIT: import + first run':34s} {s['cold_import_and_first_run_s']:18.2f}  s (wall)"
    )
    print(
        f"{'warm: anguilliform run control -t 1':34s} {s['warm_cli_run_control_t1_s']:18.2f}  s (wall, whole process)"
    )
    print(f"wrote {OUT / 'benchmarks.json'} and {OUT / 'scaling.png'}")


def _plot(scaling: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for preset in ("prescribed", "control"):
        rows = [r for r in scaling if r["preset"] == preset]
        n = np.array([r["n_links"] for r in rows])
        w = np.array([r["wall_per_sim_s"] for r in rows])
        ax.loglog(n, w, "o-", label=preset)
        for r in rows:
            ax.annotate(r["method"], (r["n_links"], r["wall_per_sim_s"]), fontsize=6)
    ref = np.array([21, 200])
    ax.loglog(ref, 0.01 * (ref / 21) ** 2, "k:", lw=0.8, label="∝ N²")
    ax.set_xlabel("number of links N")
    ax.set_ylabel("wall time per simulated second (s)")
    ax.legend(fontsize=8)
    ax.set_title("cost against N (2-core machine, 'auto' method)", fontsize=9)
    fig.tight_layout()
    fig.savefig(OUT / "scaling.png", dpi=110)


if __name__ == "__main__":
    main()
