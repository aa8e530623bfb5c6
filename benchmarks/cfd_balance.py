"""The prescribed swimmer's thrust/drag balance in Navier-Stokes water against Taylor's law at the
same kinematics: one coupled run (the cfd_swimmer benchmark's settings), then per cycle the
swimming speed, the flow's net axial force on the body and the net axial force Taylor's law
(spec (S 6-8), viscosity 0.05 Pa s) would give for the same link motion.

    python benchmarks/cfd_balance.py --cells 32 --t-end 3
"""

import argparse

import numpy as np

from anguilliform.config import load_config
from anguilliform.driver.coupled_run import simulate_navier_stokes
from anguilliform.model.fluid import taylor_forces
from cfd_swimmer import BASE


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, default=32)
    ap.add_argument("--t-end", type=float, default=3.0)
    a = ap.parse_args()
    cfg = load_config("control", {**BASE, "fluid.cells_per_length": a.cells,
                                  "simulation.t_end": a.t_end})  # fmt: skip
    ds = simulate_navier_stokes(cfg, handle_signals=False).dataset
    t, f, b = ds.time.values, cfg.fluid, cfg.body
    h = b.length / ds.sizes["link"]
    fx_taylor = np.zeros((t.size, ds.sizes["link"]))
    fy_taylor = np.zeros_like(fx_taylor)
    for k in range(t.size):
        phi = ds.phi.values[k]
        taylor_forces(ds.vx.values[k], ds.vy.values[k], np.sin(phi), np.cos(phi), h, f.density,
                      b.semi_height, f.normal_coefficient, f.tangential_coefficient, f.viscosity,
                      0 if f.tangential_law == "normal_velocity" else 1, fx_taylor[k],
                      fy_taylor[k])  # fmt: skip
    for t0 in np.arange(1.0, a.t_end - 1e-9, 1.0 / cfg.frequency):
        m = (t >= t0) & (t < t0 + 1.0 / cfg.frequency)
        print(f"[{t0:.1f}, {t0 + 1 / cfg.frequency:.1f}) s: speed {-ds.vx.values[m].mean() / b.length:.4f} BL/s,"
              f" net axial force: flow {ds.hydro_force_x.values[m].sum(1).mean():+.2e} N,"
              f" Taylor at the same kinematics {fx_taylor[m].sum(1).mean():+.2e} N"
              " (-x is forward)")  # fmt: skip


if __name__ == "__main__":
    main()
