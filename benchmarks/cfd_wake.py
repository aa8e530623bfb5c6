"""The wake figure of docs/fluid.md: the prescribed control swimmer in Navier-Stokes water,
64 cells per body length, 3 s from rest, then its vorticity snapshots.

    python benchmarks/cfd_wake.py --out wake.nc --png docs/figures/ns_wake.png
"""

import argparse
import time

from anguilliform.config import load_config
from anguilliform.driver.coupled_run import simulate_navier_stokes
from anguilliform.viz.flow import plot_wake

SETTINGS = {
    "fluid.model": "navier_stokes",
    "drive.kind": "prescribed",
    "fluid.viscosity": 0.05,
    "fluid.cells_per_length": 64,
    "fluid.box_length": 3.0,
    "fluid.box_width": 1.5,
    "fluid.lattice_viscosity": 0.005,
    "fluid.flow_output_interval": 0.05,
    "simulation.t_end": 3.0,
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="wake.nc")
    ap.add_argument("--png", default="docs/figures/ns_wake.png")
    a = ap.parse_args()
    t0 = time.process_time()
    ds = simulate_navier_stokes(load_config("control", SETTINGS), output=a.out).dataset
    print(f"CPU {time.process_time() - t0:.1f} s, {ds.attrs['flow_steps']} flow steps, "
          f"speed {ds.attrs.get('metric_swim_speed')} BL/s")  # fmt: skip
    plot_wake(ds).savefig(a.png, dpi=110)


if __name__ == "__main__":
    main()
