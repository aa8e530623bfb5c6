"""The prescribed-curvature control swimmer in Navier-Stokes water on several grids: swimming
speed, tail amplitude, mean power to the water, CPU time per simulated second (the machine
shared), and the observed order of convergence of each metric from the three finest grids.

    python benchmarks/cfd_swimmer.py --cells 48 64 96 --t-end 6
"""

import argparse
import json
import time

import numpy as np

from anguilliform.config import load_config
from anguilliform.driver.coupled_run import simulate_navier_stokes
from anguilliform.driver.errors import SimulationError

BASE = {
    "fluid.model": "navier_stokes",
    "drive.kind": "prescribed",
    "fluid.viscosity": 0.05,
    "fluid.box_length": 3.0,
    "fluid.box_width": 1.5,
    "fluid.lattice_viscosity": 0.005,
    "fluid.flow_output_interval": 0.1,
}


def run(cells: int, t_end: float, out: str | None) -> dict:
    cfg = load_config("control", {**BASE, "fluid.cells_per_length": cells,
                                  "simulation.t_end": t_end})  # fmt: skip
    t0 = time.process_time()
    try:
        ds = simulate_navier_stokes(cfg, output=out, handle_signals=False).dataset
    except SimulationError as err:
        return {"cells": cells, "failed": str(err), "cpu": time.process_time() - t0}
    cpu = time.process_time() - t0
    last = ds.time.values >= t_end - 1.0 / cfg.frequency
    return {
        "cells": cells,
        "grid": ds.attrs["flow_grid"],
        "steps": int(ds.attrs["flow_steps"]),
        "speed": float(ds.attrs.get("metric_swim_speed", np.nan)),
        "tail_amplitude": float(ds.attrs.get("metric_tail_amplitude", np.nan)),
        "power": float(ds.power_to_water.values[last].mean()),
        "cpu_per_simulated_s": cpu / t_end,
    }


def observed_order(f1: float, f2: float, f3: float, r: float) -> float:
    """Order p from three grids refined by the ratio r: (f1 - f2)/(f2 - f3) = r^p; NaN when the
    differences change sign (oscillatory, no order)."""
    q = (f1 - f2) / (f2 - f3)
    return float(np.log(q) / np.log(r)) if q > 0 else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, nargs="+", default=[48, 64, 96])
    ap.add_argument("--t-end", type=float, default=6.0)
    ap.add_argument("--out", default=None, help="NetCDF of the finest run")
    a = ap.parse_args()
    rows = []
    for k, c in enumerate(a.cells):
        rows.append(run(c, a.t_end, a.out if k == len(a.cells) - 1 else None))
        print(json.dumps(rows[-1]), flush=True)
    if len(rows) >= 3 and not any("failed" in r for r in rows[-3:]):
        c1, c2, c3 = (r["cells"] for r in rows[-3:])
        for key in ("speed", "tail_amplitude", "power"):
            f = [r[key] for r in rows[-3:]]
            if np.isclose(c2 / c1, c3 / c2):
                print(key, "observed order", observed_order(*f, c2 / c1))
            else:
                print(key, f, "(grids not in a constant ratio: no order)")


if __name__ == "__main__":
    main()
