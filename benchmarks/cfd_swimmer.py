"""The control swimmer in Navier-Stokes water on several grids: the last cycle's metrics (speed,
head and tail amplitude, wave-speed ratio, power to the water, muscle work, the share of that
power the immersed boundary's penalty and the viscosity dissipate), CPU time per simulated second
(process time, the engine's kernel compiled beforehand; the machine shared), and the three-grid
study of each metric (observed order, Richardson extrapolation, GCI of the finest grid:
anguilliform.analysis.grid_convergence) from the three finest grids.

--drive prescribed (default): the prescribed-curvature control swimmer with BASE below.
--drive muscle: the control preset's muscle drive in the fluid study's water and grid
(anguilliform.experiments.ns_study.Settings, as benchmarks/ns_cost.py).

    python benchmarks/cfd_swimmer.py --cells 64 96 144 --t-end 2 \
        --json benchmarks/results/ns_grid_prescribed.json --save-dir /tmp/nsgrid
    python benchmarks/cfd_swimmer.py --drive muscle --cells 64 96 144 --t-end 2 \
        --json benchmarks/results/ns_grid_muscle.json --save-dir /tmp/nsgrid

--restart continues each grid's run saved in --save-dir (DRIVE_CELLS.nc, or DRIVE_CELLS_tT.nc
with --from-t T) by the whole number of cycles nearest --t-end minus its last time: a saved run
ends at the first flow step at or after its end time, so a continuation to --t-end itself could
fall a fraction of a step short of a cycle and get no cycle metrics. The metrics are then over the
continuation's last cycle, the CPU time the continuation's; every cycle's mean speed is in the
row's "cycle_speeds". --from-json
merges the rows of several invocations (e.g. the grids run in parallel) and prints their study.
"""

import argparse
import json
import math
import os
import time

import numpy as np

from _ns_water import WATER
from anguilliform.analysis.grid_convergence import three_grid
from anguilliform.analysis.navier_stokes import budgets
from anguilliform.config import load_config
from anguilliform.driver import open_result
from anguilliform.driver.coupled_run import simulate_navier_stokes
from anguilliform.driver.errors import SimulationError
from anguilliform.experiments.ns_study import Settings

BASE = {
    **WATER,
    "fluid.flow_output_interval": 0.1,
}
#: the metrics of the three-grid study (row keys)
METRICS = (
    "speed",
    "tail_amplitude",
    "head_amplitude",
    "wave_speed_ratio",
    "power",
    "work_positive",
    "work_negative",
    "boundary_share",
    "viscous_share",
    "interior_share",
    "water_residual_last_cycle",
)


#: the lattice's kernel (fluid.collision, fluid.solid_collision) and the coupling's passes per
#: flow step (fluid.coupling_iterations) of the runs; main() sets them
KERNEL = {"fluid.collision": "trt", "fluid.solid_collision": 2, "fluid.coupling_iterations": 6}


def overrides(drive: str, cells: int, t_end: float) -> dict:
    if drive == "muscle":
        return {**Settings(cells=cells, t_end=t_end).overrides("navier_stokes"), **KERNEL}
    return {**BASE, **KERNEL, "fluid.cells_per_length": cells, "simulation.t_end": t_end}


def saved(save_dir: str, drive: str, cells: int, t_end: float | None = None) -> str:
    """DIR/DRIVE_CELLS[_tT].nc; a kernel other than TRT with solid collision 1 (the runs that
    predate the solid collision's key) adds _COLLISION_scN, a pass count other than 6 _pN."""
    tail = "" if t_end is None else f"_t{t_end:g}"
    col, sc = KERNEL["fluid.collision"], KERNEL["fluid.solid_collision"]
    kern = "" if (col, sc) == ("trt", 1) else f"_{col}_sc{sc}"
    passes = KERNEL["fluid.coupling_iterations"]
    kern += "" if passes == 6 else f"_p{passes}"
    return os.path.join(save_dir, f"{drive}{kern}_{cells}{tail}.nc")


def run(cells: int, t_end: float, drive: str, out: str | None, initial: str | None) -> dict:
    cfg = load_config("control", overrides(drive, cells, t_end))
    start = None if initial is None else open_result(initial)
    t_from = 0.0 if start is None else float(start.dataset.time.values[-1])
    if start is not None:  # whole cycles from the restart's own time
        t_end = t_from + max(1, round((t_end - t_from) * cfg.frequency)) / cfg.frequency
    t0 = time.process_time()
    try:
        res = simulate_navier_stokes(
            cfg, t_end=t_end, output=out, handle_signals=False, initial=start
        )
    except SimulationError as err:
        return {"cells": cells, "drive": drive, "failed": str(err), "failed_at_s": err.time,
                "quantity": err.quantity, "cpu": time.process_time() - t0}  # fmt: skip
    cpu = time.process_time() - t0
    ds, m = res.dataset, res.metrics()
    t = ds.time.values
    a, b = m.get("cycle_start_s"), m.get("cycle_end_s")
    if a is None or b is None:
        a, b = t[-1] - 1.0 / cfg.frequency, t[-1]
    last = (t >= a - 1e-9) & (t <= b + 1e-9)
    i0, i1 = int(np.argmax(last)), int(len(t) - 1 - np.argmax(last[::-1]))

    def d(name: str) -> float:
        return float(ds[name].values[i1] - ds[name].values[i0])

    w = d("work_to_water")

    def num(key: str) -> float:
        v = m.get(key)
        return float(v) if v is not None else math.nan

    return {
        "cells": cells,
        "drive": drive,
        "collision": cfg.fluid.collision,
        "solid_collision": cfg.fluid.solid_collision,
        "iterations": cfg.fluid.coupling_iterations,
        "grid": ds.attrs["flow_grid"],
        "t_from": t_from,
        "t_end": float(t[-1]),
        "cycle": [float(t[i0]), float(t[i1])],
        "steps": int(ds.attrs["flow_steps"]),
        "flow_dt_s": float(ds.attrs["flow_dt"]),
        "speed": num("swim_speed"),
        "speed_drift_per_cycle": num("speed_drift_per_cycle"),
        "tail_amplitude": num("tail_amplitude"),
        "head_amplitude": num("head_amplitude"),
        "wave_speed_ratio": num("wave_speed_ratio"),
        "curvature_wave_speed": num("curvature_wave_speed"),
        "cycle_speeds": cycle_speeds(ds, cfg.frequency, cfg.body.length),
        "power": float(ds.power_to_water.values[last].mean()),
        "work_positive": num("work_positive") if drive == "muscle" else math.nan,
        "work_negative": num("work_negative") if drive == "muscle" else math.nan,
        "work_to_water": w,
        "boundary_share": d("boundary_dissipation") / w if w else math.nan,
        "viscous_share": d("viscous_dissipation") / w if w else math.nan,
        "interior_share": d("interior_dissipation") / w
        if w and "interior_dissipation" in ds
        else math.nan,
        "water_residual_last_cycle": budgets(ds, cfg, t[i0], t[i1])["energy_residual_fraction"],
        "water_residual_from_start": budgets(ds, cfg)["energy_residual_fraction"],
        "body_residual_from_start": budgets(ds, cfg)["body_energy_residual_fraction"],
        "momentum_residual_from_start": budgets(ds, cfg)["momentum_residual_fraction"],
        "cpu": cpu,
        "cpu_per_simulated_s": cpu / (float(t[-1]) - t_from),
    }


def cycle_speeds(ds, frequency: float, length: float) -> list[list[float]]:
    """[cycle end (s), mean speed over the cycle (BL/s)] of every whole cycle recorded, counted
    back from the last sample: the centre of mass's displacement over the cycle, its start
    interpolated as in analysis.swimming.swimming_metrics; ``length`` the body's (m)."""
    t, period = ds.time.values, 1.0 / frequency
    com = ds["com_x"].values, ds["com_y"].values
    out, t1 = [], float(t[-1])
    while t1 - period >= t[0] - 1e-9:
        t0 = max(t1 - period, float(t[0]))
        d = [np.interp(t1, t, c) - np.interp(t0, t, c) for c in com]
        out.append([t1, float(math.hypot(*d) / period / length)])
        t1 -= period
    return out[::-1]


def study(rows: list[dict]) -> dict:
    """The three-grid study of every metric from the three finest rows (a constant ratio)."""
    ok = [r for r in rows if "failed" not in r]
    if len(ok) < 3:
        return {}
    r1, r2, r3 = ok[-3:]
    ratio = r2["cells"] / r1["cells"]
    if not np.isclose(r3["cells"] / r2["cells"], ratio):
        return {"note": "grids not in a constant ratio: no order"}
    return {
        k: three_grid(r1[k], r2[k], r3[k], ratio)
        for k in METRICS
        if all(math.isfinite(r.get(k, math.nan)) for r in (r1, r2, r3))
    }


def finite(x):
    """``x`` with every nan as None (strict JSON)."""
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, list):
        return [finite(v) for v in x]
    return None if isinstance(x, float) and math.isnan(x) else x


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, nargs="+", default=[48, 64, 96])
    ap.add_argument("--t-end", type=float, default=6.0)
    ap.add_argument("--drive", choices=["prescribed", "muscle"], default="prescribed")
    ap.add_argument("--out", default=None, help="NetCDF of the finest run")
    ap.add_argument("--json", default=None, help="JSON of the rows and the three-grid study")
    ap.add_argument("--save-dir", default=None, help="every run's NetCDF: DIR/DRIVE_CELLS.nc")
    ap.add_argument("--restart", action="store_true", help="continue the --save-dir runs")
    ap.add_argument("--from-t", type=float, default=None,
                    help="with --restart: continue DRIVE_CELLS_tT.nc (T this) instead")  # fmt: skip
    ap.add_argument("--collision", choices=["trt", "cumulant"], default="trt",
                    help="fluid.collision of the runs")  # fmt: skip
    ap.add_argument("--solid-collision", type=int, choices=[1, 2, 3], default=2,
                    help="fluid.solid_collision (lbmpy's PSM solid collision) of the runs")  # fmt: skip
    ap.add_argument("--iterations", type=int, default=6,
                    help="fluid.coupling_iterations (the coupling's passes per flow step)")  # fmt: skip
    ap.add_argument("--from-json", nargs="+", default=None,
                    help="no runs: the rows of these JSON files (by cells) and their study")  # fmt: skip
    a = ap.parse_args()
    KERNEL.update({"fluid.collision": a.collision, "fluid.solid_collision": a.solid_collision,
                   "fluid.coupling_iterations": a.iterations})  # fmt: skip
    if a.from_json:
        docs = [json.load(open(f)) for f in a.from_json]
        rows = sorted((r for d in docs for r in d["rows"]), key=lambda r: r["cells"])
        rows = [{k: math.nan if v is None else v for k, v in r.items()} for r in rows]
        doc = {"drive": docs[0]["drive"], "t_end": docs[0]["t_end"],
               "restart": docs[0]["restart"], "rows": rows, "study": study(rows)}  # fmt: skip
        if a.json:
            with open(a.json, "w") as fh:
                json.dump(finite(doc), fh, indent=1)
        for key, s in doc["study"].items():
            print(key, json.dumps(finite(s)))
        return
    if a.restart and not a.save_dir:
        ap.error("--restart needs --save-dir (the runs to continue)")
    if a.out and a.save_dir:
        ap.error("--out and --save-dir: give one (--save-dir keeps every run's NetCDF)")
    warm = load_config("control", overrides(a.drive, 24, 1.0))
    simulate_navier_stokes(warm, handle_signals=False, t_end=0.05)  # compile the kernels first
    rows = []
    for k, c in enumerate(a.cells):
        out = a.out if k == len(a.cells) - 1 else None
        initial = saved(a.save_dir, a.drive, c, a.from_t) if a.restart else None
        if a.save_dir:
            out = saved(a.save_dir, a.drive, c, a.t_end if a.restart else None)
        rows.append(run(c, a.t_end, a.drive, out, initial))
        print(json.dumps(rows[-1]), flush=True)
        if a.json:  # after every grid, so that a long study's finished rows are kept
            with open(a.json, "w") as fh:
                doc = {"drive": a.drive, "t_end": a.t_end, "restart": a.restart,
                       "rows": rows, "study": study(rows)}  # fmt: skip
                json.dump(finite(doc), fh, indent=1)
    for key, s in study(rows).items():
        print(key, json.dumps(s))


if __name__ == "__main__":
    main()
