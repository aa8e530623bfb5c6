"""The energy and momentum budgets of the prescribed-curvature control swimmer in Navier-Stokes
water on several grids (docs/fluid.md, "Budgets"): every term of
anguilliform.analysis.navier_stokes.budgets, the closure's residual and the CPU time (the machine
shared).

    python benchmarks/cfd_budgets.py --cells 32 48 64 --t-end 0.43                       # the default kernel
    python benchmarks/cfd_budgets.py --cells 32 --t-end 1 --drive muscle
    python benchmarks/cfd_budgets.py --cells 32 48 64 --t-end 0.43 --solid-collision 1   # the older tables
    python benchmarks/cfd_budgets.py --cells 48 --lattice-viscosity 0.0025 0.005 0.01     # against tau
    python benchmarks/cfd_budgets.py --cells 32 48 --t-end 1 --iterations 6 12 24 48       # against the passes
"""

import argparse
import json
import time

from _ns_water import WATER
from anguilliform.analysis.navier_stokes import budgets
from anguilliform.config import load_config
from anguilliform.driver.coupled_run import simulate_navier_stokes

BASE = {
    **WATER,
    "fluid.flow_output_interval": 0.05,
    "simulation.output_interval": 0.01,
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[32, 48, 64])
    ap.add_argument("--t-end", type=float, default=0.43, help="s")
    ap.add_argument("--iterations", type=int, nargs="+", default=[6],
                    help="fluid.coupling_iterations (the coupling's passes per flow step)")  # fmt: skip
    ap.add_argument("--drive", default="prescribed", choices=["prescribed", "muscle"])
    ap.add_argument("--solid-collision", type=int, default=2, choices=[1, 2, 3],
                    help="fluid.solid_collision")  # fmt: skip
    ap.add_argument("--lattice-viscosity", type=float, nargs="+", default=[WATER["fluid.lattice_viscosity"]],
                    help="fluid.lattice_viscosity (nu dt / dx^2): the relaxation time tau = 1/2 + 3 of it")  # fmt: skip
    args = ap.parse_args()
    rows = []
    for cells in args.cells:
        for nu_lat in args.lattice_viscosity:
            for passes in args.iterations:
                rows.append(row(cells, nu_lat, passes, args))
                print(json.dumps(rows[-1]), flush=True)


def row(cells: int, nu_lat: float, passes: int, args: argparse.Namespace) -> dict:
    """The budgets' terms, the CPU time and the centre of mass's x displacement (m)."""
    cfg = load_config("control", {**BASE, "fluid.cells_per_length": cells,
                                  "fluid.lattice_viscosity": nu_lat,
                                  "fluid.coupling_iterations": passes,
                                  "drive.kind": args.drive,
                                  "fluid.solid_collision": args.solid_collision})  # fmt: skip
    cpu = time.process_time()
    ds = simulate_navier_stokes(cfg, t_end=args.t_end, handle_signals=False).dataset
    return {"cells": cells, "lattice_viscosity": nu_lat, "iterations": passes,
            "cpu_s": time.process_time() - cpu,
            "com_x_change": float(ds.com_x.values[-1] - ds.com_x.values[0]),
            **budgets(ds, cfg)}  # fmt: skip


if __name__ == "__main__":
    main()
