"""The water inside the coupled chain's outline: density and the viscous dissipation split by the
cells' solid fraction (outside, partly covered, fully covered), and the water's energy residual,
for a choice of lbmpy's collision and PSM solid collision (docs/fluid.md, "Grid convergence of
the coupled swimmer").

    python benchmarks/cfd_interior.py --cells 108 --t-end 0.5 --solid-collision 1 2
    python benchmarks/cfd_interior.py --saved DIR/prescribed_144.nc DIR/prescribed_trt_sc2_144.nc

The first runs (from rest, its own loop of CoupledRun steps) give, over the run: the water's
budget terms (D_v the budget's, weighted by the fluid share 1 - B), the stress-based dissipation
of the water's cells (solid fraction 0), of the partly and of the fully covered cells, the
budget's residual with each choice (the budget's: D_v and the interior's D_int), and the largest |rho - 1| per kind of cell. --saved reads
the last state of saved runs (cfd_swimmer.py --save-dir) and gives, per kind of cell, the
largest |rho - 1| and |Pi_xy| (the non-equilibrium shear stress, lattice units) there.
"""

import argparse
import json
import time

import numpy as np

from _ns_water import WATER
from anguilliform.config import load_config
from anguilliform.driver.coupled import CoupledRun
from anguilliform.driver.coupled_budget import Budget, pulled, viscous_dissipation
from anguilliform.model.flow import C, Lattice

BASE = {**WATER}


def neq_stress(fp: np.ndarray) -> float:
    """The largest |Pi_neq| component (lattice units) over the cells of fp (n, 9)."""
    if fp.size == 0:
        return 0.0
    rho, m = fp.sum(-1), fp @ C
    pxx = fp @ (C[:, 0] ** 2) - rho / 3 - m[:, 0] ** 2 / rho
    pyy = fp @ (C[:, 1] ** 2) - rho / 3 - m[:, 1] ** 2 / rho
    pxy = fp @ (C[:, 0] * C[:, 1]) - m[:, 0] * m[:, 1] / rho
    return float(np.abs(np.stack([pxx, pyy, pxy])).max())


def diagnose(cells: int, t_end: float, collision: str, solid: int) -> dict:
    cfg = load_config("control", {**BASE, "fluid.cells_per_length": cells})
    run = CoupledRun(cfg)
    g = run.grid
    run.lat = Lattice(g.nx, g.ny, g.tau, collision=collision, solid_collision=solid)
    budget = Budget(run)
    e0 = budget.values()["water_kinetic_energy"]
    energy = g.force * g.dx
    dv = {"fluid": 0.0, "partial": 0.0, "covered": 0.0, "all_cells": 0.0,
          "covered_neq_stress": 0.0}  # fmt: skip
    rho_dev = {"fluid": 0.0, "partial": 0.0, "covered": 0.0}
    n_steps, cpu0 = 0, time.process_time()
    while run.t < t_end - 1e-9:
        fp = pulled(budget.f_start)
        run.step()
        eps = run.last_outline.eps[1:-1, 1:-1]
        rho = fp.sum(-1)
        for name, m in (("fluid", eps == 0), ("partial", (eps > 0) & (eps < 1)),
                        ("covered", eps >= 1)):  # fmt: skip
            if m.any():
                dv[name] += energy * viscous_dissipation(fp[m], g.tau)
                rho_dev[name] = max(rho_dev[name], float(np.abs(rho[m] - 1).max()))
        dv["all_cells"] += energy * viscous_dissipation(fp, g.tau)
        dv["covered_neq_stress"] = max(dv["covered_neq_stress"], neq_stress(fp[eps >= 1]))
        budget.step()
        n_steps += 1
    v = budget.values()
    w = v["work_to_water"]
    dke = v["water_kinetic_energy"] - e0
    d_int = v["interior_dissipation"]
    r = w - dke - v["viscous_dissipation"] - d_int - v["boundary_dissipation"] - v["sponge_energy"]
    r_fluid = w - dke - dv["fluid"] - v["boundary_dissipation"] - v["sponge_energy"]
    r_all = w - dke - dv["all_cells"] - v["boundary_dissipation"] - v["sponge_energy"]
    return {
        "cells": cells, "t_end": run.t, "collision": collision, "solid_collision": solid,
        "steps": n_steps, "cpu": time.process_time() - cpu0,
        "W": w, "dKE": dke, "D_v": v["viscous_dissipation"], "D_int": d_int, "D_b": v["boundary_dissipation"],
        "E_s": v["sponge_energy"], "R_over_W": r / w,
        "D_v_by_cells": dv, "R_over_W_fluid_cells_only": r_fluid / w,
        "R_over_W_all_cells": r_all / w,
        "max_rho_dev_by_cells": rho_dev,
        "tail_y": float(run.midpoints(run.y)[1][-1]),
    }  # fmt: skip


def saved(path: str) -> dict:
    """Density and shear stress by kind of cell in the last state of a saved run."""
    from anguilliform.driver import open_result
    from anguilliform.driver.coupled_restart import restore_state

    res = open_result(path)
    run = CoupledRun(res.config)
    restore_state(run, res.dataset)
    eps = run.body_outline().eps[1:-1, 1:-1]
    f = run.lat.f[1:-1, 1:-1]
    rho, m = f.sum(-1), f @ C
    pxy = f @ (C[:, 0] * C[:, 1]) - m[..., 0] * m[..., 1] / rho
    row: dict = {"file": path, "t": run.t, "solid_collision": res.config.fluid.solid_collision}
    for name, k in (("water", eps == 0), ("partial", (eps > 0) & (eps < 1)), ("covered", eps >= 1)):
        row[name] = {"cells": int(k.sum()), "max_rho_dev": float(np.abs(rho[k] - 1).max()),
                     "max_pxy": float(np.abs(pxy[k]).max())}  # fmt: skip
    return row


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, nargs="+", default=[72])
    ap.add_argument("--t-end", type=float, default=0.5)
    ap.add_argument("--collision", nargs="+", default=["trt"])
    ap.add_argument("--solid-collision", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--json", default=None)
    ap.add_argument("--saved", nargs="+", default=None, help="no runs: saved runs' last states")
    a = ap.parse_args()
    if a.saved:
        for path in a.saved:
            print(json.dumps(saved(path)), flush=True)
        return
    rows = []
    for c in a.cells:
        for col in a.collision:
            for s in a.solid_collision:
                rows.append(diagnose(c, a.t_end, col, s))
                print(json.dumps(rows[-1]), flush=True)
                if a.json:
                    with open(a.json, "w") as fh:
                        json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
