"""Cost against N for both drives and every compiled method (not part of the test run):
`python benchmarks/scaling.py [--sizes 21 50 100 200] [--repeats 3] [--t-end 2] [--replot]`.

Every (N, drive) and method runs in one process, the repeats as the outer loop so that every cell
sees the same load drift, after an untimed warm-up (JIT cache loaded): the 'auto' rule before issue 15
(dopri5 / rkc), 'rosw', 'ark4'; today's 'auto' is the method it picks (its cost: that method's,
without the stiffness estimate of 'auto', ~10-30 ms per run). Wall time of the whole ``simulate`` per
simulated second (plan, integration, dataset, metrics), medians; right-hand-side evaluations per
simulated second; the swim speed of each method (they must agree). Writes
benchmarks/results/scaling.json (with the commit and the load before and after) and scaling.png.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

from anguilliform import load_config, simulate
from anguilliform.model import Swimmer
from anguilliform.numerics.policy import solver_method
from run import old_auto  # the 'auto' rule before issue 15 (benchmarks/run.py)

OUT = Path(__file__).parent / "results"
PRESETS = ("prescribed", "control")


def _commit() -> str:
    out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                         cwd=Path(__file__).parent, check=False)  # fmt: skip
    return out.stdout.strip()


def rows(sizes: list[int], repeats: int, t_end: float) -> list[dict]:
    """Every (drive, N) and method; the repeats are the outer loop, so that every cell of the
    table, across N too, sees the same load drift (the exponents compare cells of different N)."""
    out, cells = [], []
    for n in sizes:
        for preset in PRESETS:
            sw = Swimmer.from_config(load_config(preset, {"simulation.n_links": n}))
            methods = {"old auto": old_auto(preset, n), "rosw": "rosw", "ark4": "ark4"}
            r: dict = {"preset": preset, "n_links": n, "spectral_radius": sw.stiffness_estimate(),
                       "auto": solver_method(sw), "methods": {}}  # fmt: skip
            over = {"simulation.n_links": n, "simulation.t_end": t_end, "simulation.stop": "t_end"}
            for label, method in methods.items():  # warm-up: compiled code loaded
                simulate(load_config(preset, {**over, "simulation.t_end": 1.0,
                                              "simulation.method": method}))  # fmt: skip
                r["methods"][label] = {"method": method, "runs": []}
                cells.append((r, label, load_config(preset, {**over, "simulation.method": method})))
            out.append(r)
    for _ in range(repeats):
        for r, label, cfg in cells:
            t0 = time.perf_counter()
            res = simulate(cfg)
            cell = r["methods"][label]
            cell["runs"].append((time.perf_counter() - t0) / t_end)
            cell["nfev_per_s"] = res.nfev / t_end
            cell["swim_speed"] = res.metrics()["swim_speed"]
    for r in out:
        for cell in r["methods"].values():
            cell["wall_per_sim_s"] = statistics.median(cell["runs"])
        r["auto_wall_per_sim_s"] = next(
            (v["wall_per_sim_s"] for v in r["methods"].values() if v["method"] == r["auto"]), None
        )
    return out


def exponents(rows: list[dict], lo: int, hi: int) -> dict:
    """d log(cost) / d log N between N = lo and hi, per drive and method."""
    res: dict = {}
    for preset in PRESETS:
        by_n = {r["n_links"]: r for r in rows if r["preset"] == preset}
        if lo not in by_n or hi not in by_n:
            continue
        for label in by_n[lo]["methods"]:
            a = by_n[lo]["methods"][label]["wall_per_sim_s"]
            b = by_n[hi]["methods"][label]["wall_per_sim_s"]
            res[f"{preset}, {label}"] = float(np.log(b / a) / np.log(hi / lo))
        a, b = by_n[lo]["auto_wall_per_sim_s"], by_n[hi]["auto_wall_per_sim_s"]
        if a is not None and b is not None:
            res[f"{preset}, auto"] = float(np.log(b / a) / np.log(hi / lo))
    return res


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    styles = {"old auto": "s:", "rosw": "^--", "ark4": "o-"}
    for preset, color in (("prescribed", "C0"), ("control", "C1")):
        sel = [r for r in rows if r["preset"] == preset]
        n = np.array([r["n_links"] for r in sel])
        for label, style in styles.items():
            w = np.array([r["methods"][label]["wall_per_sim_s"] for r in sel])
            name = "dopri5/rkc (auto before)" if label == "old auto" else label
            ax.loglog(n, w, style, color=color, label=f"{preset}, {name}")
    # issue 15's targets for the control case (s per simulated s)
    ax.loglog([21, 100, 200], [0.015, 0.05, 0.12], "*", color="C1", mfc="none", ms=11,
              label="control, issue 15 target")  # fmt: skip
    ref = np.array([21.0, 200.0])
    ax.loglog(ref, 0.01 * ref / 21, "k--", lw=0.8, label="∝ N")
    ax.loglog(ref, 0.03 * (ref / 21) ** 2, "k:", lw=0.8, label="∝ N²")
    ax.set_xlabel("number of links N")
    ax.set_ylabel("wall time per simulated second (s)")
    ax.legend(fontsize=7)
    ax.set_title("whole run, per simulated second (2-core VM, methods interleaved)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[21, 50, 100, 200])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument(
        "--replot", action="store_true", help="only redraw scaling.png from scaling.json"
    )
    args = ap.parse_args()
    if args.replot:
        plot(json.loads((OUT / "scaling.json").read_text())["rows"], OUT / "scaling.png")
        return
    load0 = os.getloadavg()[0]
    table = rows(args.sizes, args.repeats, args.t_end)
    for r in table:
        cells = "  ".join(
            f"{k} {v['wall_per_sim_s']:.4f} s/s ({v['method']}, {v['nfev_per_s']:.0f} rhs/s)"
            for k, v in r["methods"].items()
        )
        print(f"{r['preset']:10s} N = {r['n_links']:3d}  {cells}  auto: {r['auto']}", flush=True)
    lo, hi = (50, 200) if {50, 200} <= set(args.sizes) else (min(args.sizes), max(args.sizes))
    exp = exponents(table, lo, hi)
    for k, v in exp.items():
        print(f"exponent N = {lo} -> {hi}, {k}: {v:.2f}")
    record = {"command": "python benchmarks/scaling.py " + " ".join(
        f"--{k.replace('_', '-')} {' '.join(map(str, v)) if isinstance(v, list) else v}"
        for k, v in vars(args).items() if k != "replot"), "commit": _commit(), "load_before": load0,
        "load_after": os.getloadavg()[0], "rows": table, f"exponents_{lo}_{hi}": exp}  # fmt: skip
    OUT.mkdir(exist_ok=True)
    (OUT / "scaling.json").write_text(json.dumps(record, indent=1))
    plot(table, OUT / "scaling.png")


if __name__ == "__main__":
    main()
