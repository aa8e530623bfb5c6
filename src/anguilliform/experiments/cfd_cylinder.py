"""The flow engine alone: flow past a circular cylinder at Re = 100 (docs/fluid.md).

A cylinder of D cells in a doubly periodic box of (length x width) diameters, held at rest by the
partially saturated cells; a sponge of ``sponge`` diameters at the box's x ends (PSM weight rising
quadratically to 1/2, object velocity the free stream U) re-imposes the free stream, so the box is a
periodic row of cylinders, blockage D/H = 1/width. The drag and lift are the sums of the engine's
per-cell object force over the cylinder's cells; St from the lift's zero crossings over the second
half of the run, C_d its mean there.

    python -m anguilliform.experiments.cfd_cylinder --diameter 16 --steps 20000
"""

from __future__ import annotations

import argparse
import time
from typing import NamedTuple

import numpy as np

from .._io import ArgumentParser
from ..model.flow import COLLISIONS, Lattice, psm_weight


class CylinderResult(NamedTuple):
    strouhal: float  # f D / U (-)
    drag: float  # mean C_d = F_x / (rho U^2 D / 2) (-)
    lift_amplitude: float  # max |C_l - mean| (-)
    periods: int  # shedding periods measured
    cpu_per_step: float  # CPU time per step (s; the machine shared)
    cells: int


MIN_DIAMETER = 4  # cells: below this the one-cell ramp is most of the circle
MAX_SPEED = 0.2  # lattice units (Mach 0.35): beyond it the lattice is not incompressible


def check_inputs(
    diameter: int, speed: float, length: float, width: float, sponge: float, steps: int
) -> None:
    """Refuse, in one line naming the option, its value and the allowed range, a case the run
    cannot measure: the cylinder (centre at length/4) must be clear of the upstream sponge and
    fit across the box."""
    if diameter < MIN_DIAMETER:
        raise ValueError(f"--diameter = {diameter}: allowed >= {MIN_DIAMETER} cells")
    if not 0 < speed <= MAX_SPEED:
        raise ValueError(f"--speed = {speed}: allowed 0 < speed <= {MAX_SPEED} (lattice units)")
    if length < 4 * (sponge + 0.5):
        raise ValueError(
            f"--length = {length}: allowed >= {4 * (sponge + 0.5):g} diameters (the cylinder at "
            f"length/4 clear of the {sponge:g}-diameter sponge)"
        )
    if width < 2:
        raise ValueError(f"--width = {width}: allowed >= 2 diameters (blockage <= 1/2)")
    if steps < 2:
        raise ValueError(f"--steps = {steps}: allowed >= 2")


def cylinder(
    diameter: int = 8,
    speed: float = 0.1,
    reynolds: float = 100.0,
    length: float = 20.0,
    width: float = 8.0,
    sponge: float = 2.0,
    steps: int = 6000,
    collision: str = "trt",
) -> CylinderResult:
    """Run the cylinder case: ``diameter`` D in cells, ``speed`` U in lattice units (Mach
    U sqrt 3), box ``length`` x ``width`` and ``sponge`` in diameters, ``steps`` LBM steps,
    ``collision`` the lattice's collision operator (model/flow.py COLLISIONS)."""
    check_inputs(diameter, speed, length, width, sponge, steps)
    d = int(diameter)
    nx, ny = int(round(length * d)), int(round(width * d))
    tau = 3.0 * speed * d / reynolds + 0.5
    lat = Lattice(nx, ny, tau, (speed, 0.0), collision=collision)
    x, y = np.meshgrid(np.arange(nx + 2) - 0.5, np.arange(ny + 2) - 0.5, indexing="ij")
    # the centre off the grid's symmetry by 0.3 cells, so that shedding starts by itself
    dist = np.hypot(x - 0.25 * nx, y - 0.5 * ny - 0.3) - 0.5 * d
    eps = np.clip(0.5 - dist, 0.0, 1.0)
    body = eps > 0
    xs = np.minimum(x, nx - x) / (sponge * d)
    lat.B[...] = np.maximum(psm_weight(eps, tau), np.where(xs < 1, 0.5 * (1 - xs) ** 2, 0.0))
    lat.ub[..., 0] = np.where(body, 0.0, speed)
    fx, fy = np.empty(steps), np.empty(steps)
    t0 = time.process_time()
    for n in range(steps):
        lat.step()
        fx[n] = lat.F[..., 0][body].sum()
        fy[n] = lat.F[..., 1][body].sum()
    cpu = (time.process_time() - t0) / steps
    q = 0.5 * speed**2 * d
    half = steps // 2
    cl = fy[half:] / q
    cl = cl - cl.mean()
    up = np.flatnonzero((cl[:-1] < 0) & (cl[1:] >= 0))
    periods = max(len(up) - 1, 0)
    st = d * periods / (speed * (up[-1] - up[0])) if periods > 0 else 0.0
    return CylinderResult(st, fx[half:].mean() / q, float(np.abs(cl).max()), periods, cpu, nx * ny)


def main() -> None:
    ap = ArgumentParser(
        description=__doc__.split("\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    ap.add_argument("--diameter", type=int, default=16, help="cylinder diameter D (cells)")
    ap.add_argument("--speed", type=float, default=0.1, help="free stream U (lattice units)")
    ap.add_argument("--length", type=float, default=20.0, help="box length (diameters)")
    ap.add_argument("--width", type=float, default=8.0, help="box width (diameters)")
    ap.add_argument("--steps", type=int, default=20000, help="lattice steps")
    ap.add_argument("--collision", choices=list(COLLISIONS), default="trt", help="collision")
    a = ap.parse_args()
    try:
        r = cylinder(a.diameter, a.speed, 100.0, a.length, a.width, 2.0, a.steps, a.collision)
    except ValueError as err:  # an input refused: one line, exit 2
        ap.error(str(err))
    st = f"{r.strouhal:.4f}" if r.periods > 0 else "- (no shedding period yet: more --steps)"
    print(
        f"D={a.diameter} box {r.cells} cells: St={st} C_d={r.drag:.4f} "
        f"C_l'={r.lift_amplitude:.3f} periods={r.periods} cpu/step={1e3 * r.cpu_per_step:.2f} ms"
    )


if __name__ == "__main__":
    main()
