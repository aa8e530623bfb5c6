"""A rigid link towed at constant speed through water at rest (docs/fluid.md, "Navier-Stokes
water"): the engine's drag on one of the chain's link outlines against the 2-D Oseen drag and
against the package's Taylor law at the coupled swimmer's grid and scaling.

In the link's frame: the link (a rectangle of length h and half-width b, the chain's outline of
:mod:`~anguilliform.model.immersed`) held at rest by the partially saturated cells in a doubly
periodic box, a sponge at the box's x ends (PSM weight up to 1/2, object velocity the stream U)
re-imposing the stream. The drag is the sum of the engine's per-cell object force over the
link's cells, the mean of its last quarter of samples.

    python -m anguilliform.experiments.cfd_towed --cells 32 --steps 6000
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from .._io import ArgumentParser
from ..model.flow import Lattice, psm_weight
from ..model.immersed import link_loads, outline


def towed_link(
    length: float, half_width: float, speed: float, nu: float, nx: int, ny: int, steps: int,
    broadside: bool = True, sponge: float = 12.0,
) -> float:  # fmt: skip
    """Drag along the stream (lattice force units: momentum per step per unit depth) on a link of
    ``length`` x 2 ``half_width`` cells in a stream of ``speed`` (dx/dt), lattice viscosity ``nu``
    (dx^2/dt), box nx x ny cells, ``steps`` steps; broadside (link across the stream) or
    edgewise; ``sponge`` cells at each x end."""
    if not 0 < speed <= 0.1:
        raise ValueError(f"speed = {speed} dx/dt outside (0, 0.1]")
    if steps < 1:
        raise ValueError(f"steps = {steps}: allowed >= 1")
    tau = 3.0 * nu + 0.5
    lat = Lattice(nx, ny, tau, u0=(speed, 0.0))
    shape = (nx + 2, ny + 2)
    z = np.zeros(1)
    phi = np.array([0.5 * np.pi if broadside else 0.0])
    o = outline(shape, 0.0, 1.0, np.array([0.4 * nx]), np.array([0.5 * ny]), phi, z, z, z,
                float(length), np.array([float(half_width)]))  # fmt: skip
    x = np.arange(nx + 2) - 0.5
    xs = np.minimum(x, nx - x) / sponge
    sp = np.where(xs < 1, 0.5 * (1 - xs) ** 2, 0.0)[:, None] * np.ones(ny + 2)
    lat.B[...] = np.maximum(psm_weight(o.eps, tau), sp)
    lat.ub[...] = np.where((o.eps > 0)[..., None], 0.0, np.array([speed, 0.0]))
    every = max(steps // 40, 1)
    drag = []
    for k in range(steps):
        lat.step()
        if (k + 1) % every == 0:
            drag.append(float(link_loads(o, lat.F, 1)[0][0]))
    return float(np.mean(drag[-max(len(drag) // 4, 1) :]))


def oseen_drag(radius: float, speed: float, nu: float) -> float:
    """Lamb's Oseen drag per unit depth on a circle of ``radius`` at low Re (rho = 1):
    4 pi nu U / (1/2 - gamma - ln(U r / 4 nu)); a flat link's equivalent radius is (h/2 + b)/2."""
    return 4 * np.pi * nu * speed / (0.5 - np.euler_gamma - np.log(speed * radius / (4 * nu)))


def swimmer_scale(cells: int, steps: int) -> list[dict]:
    """The prescribed benchmark's straight body (one rectangle of the mean half-width, water
    viscosity 0.05 Pa s, lattice viscosity 0.005) towed broadside at 0.05 m/s and edgewise at
    0.08 m/s, in newtons (times the height 2a) against Taylor's law over the body length."""
    from ..config import load_config
    from ..driver.coupled import flow_grid
    from ..model.swimmer import Swimmer

    cfg = load_config("control", {
        "fluid.model": "navier_stokes", "drive.kind": "prescribed", "fluid.viscosity": 0.05,
        "fluid.cells_per_length": cells, "fluid.lattice_viscosity": 0.005,
    })  # fmt: skip
    g, sw = flow_grid(cfg), Swimmer.from_config(cfg)
    ln, a, rho, mu = cfg.body.length, cfg.body.semi_height, cfg.fluid.density, cfg.fluid.viscosity
    rows = []
    for v, broadside in ((0.05, True), (0.08, False)):
        u = v * g.dt / g.dx
        f = towed_link(cells, float(sw.b_link.mean()) / g.dx, u, (g.tau - 0.5) / 3, 6 * cells,
                       3 * cells, steps, broadside, sponge=cells / 4)  # fmt: skip
        if broadside:  # Taylor's normal law, (S 7)
            taylor = ln * (rho * a * v * v + np.sqrt(8 * rho * a * mu) * v**1.5)
        else:  # the tangential law with |v_t| (the default's sqrt|v_n| gives 0 here)
            taylor = ln * 1.35 * np.sqrt(2 * rho * a * mu) * v**1.5
        rows.append({"speed_m_s": v, "broadside": broadside, "reynolds_l": rho * v * ln / mu,
                     "drag_N": f * g.force, "taylor_N": taylor,
                     "ratio": f * g.force / taylor})  # fmt: skip
    return rows


def main() -> None:
    ap = ArgumentParser(
        description=" ".join(__doc__.split("\n\n")[0].split()),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    ap.add_argument("--cells", type=int, default=32, help="cells per body length")
    ap.add_argument("--steps", type=int, default=6000, help="lattice steps per tow")
    a = ap.parse_args()
    try:
        rows = swimmer_scale(a.cells, a.steps)
    except ValueError as err:  # an input refused (ConfigError is one): one line, exit 2
        ap.error(str(err))
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
