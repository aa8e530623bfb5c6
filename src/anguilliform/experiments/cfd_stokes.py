"""The Stokes limit of the flow engine and the immersed outline (docs/fluid.md, "Stokes limit: a
periodic array of cylinders"): steady Stokes flow through a square periodic array of bodies, one
body in a fully periodic square box of L x L cells (no sponge), held at rest by the partially
saturated cells (the package's one-cell ramp of the signed distance, model/immersed.py) and the
fluid driven by a uniform body force g along x (lbmpy's Guo force model, model/flow.py).

The exact solution for circles of solid area fraction c (Sangani & Acrivos 1982, Int. J.
Multiphase Flow 8: 193, eq. for the square array; its first three terms Hasimoto 1959, J. Fluid
Mech. 5: 317) is the drag per unit length

    F / (mu U) = 4 pi / (-1/2 ln c - 0.738 + c - 0.887 c^2 + 2.039 c^3 + O(c^4)),

F the force per body, balancing the mean pressure gradient G over the cell, F = G L^2 (a body
force g on the fluid is the pressure gradient G = g), and U the superficial velocity, the flux
per unit width (the mean over the whole cell, solid included). Here F is measured as the sum of
the engine's per-cell object force over the body's cells (the coupling's link force) plus the
force of the equivalent pressure gradient on the body's solid weight, g sum B; at steady state it
is g L^2 but for ``balance``: in a partly covered cell lbmpy's forcing and object force differ
from (1 - B) g and the solid's share by O(B (1 - B) g) (0.04-0.7 % of g L^2 here). U is the mean
momentum over the mean density.

    python -m anguilliform.experiments.cfd_stokes circle --fraction 0.05 --box 32 48 72
    python -m anguilliform.experiments.cfd_stokes link --box 48 72 108 --orientation broadside
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from typing import NamedTuple

import numpy as np

from .._io import ArgumentParser
from ..analysis.grid_convergence import three_grid
from ..config import Config
from ..model.flow import Lattice, psm_weight
from ..model.immersed import link_loads, outline

SA_COEFFS = (-0.738, 1.0, -0.887, 2.039)  # Sangani & Acrivos (1982), square array: c^0..c^3


MIN_BOX = 8  # cells: the smallest periodic box the studies accept


def sangani_acrivos(fraction: float) -> float:
    """F / (mu U) of a square periodic array of circular cylinders at solid area fraction
    ``fraction`` (-), Stokes flow, U the superficial velocity; the c^3 expansion, within 0.1 %
    of Sangani & Acrivos' Table 1 (their full solution) for c <= 0.1 and 1.5 % at c = 0.2
    (12 % at 0.3: refused)."""
    c = float(fraction)
    if not 0.0 < c <= 0.2:
        raise ValueError(f"fraction = {fraction}: the expansion needs 0 < c <= 0.2")
    a0, a1, a2, a3 = SA_COEFFS
    return 4 * np.pi / (-0.5 * np.log(c) + a0 + a1 * c + a2 * c * c + a3 * c**3)


class StokesResult(NamedTuple):
    drag: float  # F / (mu U), measured (-)
    force: float  # F = outline's object force + g sum B (lattice force per unit depth)
    velocity: float  # U, superficial (dx/dt)
    balance: float  # (outline's force - g sum (1 - B)) / (g L^2): steady-state residual (-)
    reynolds: float  # U D / nu, D the body's width across the stream (-)
    steps: int
    change: float  # relative change of U over the last convergence block (-)
    cpu: float  # CPU time (s)


def _signed_distance_circle(n: int, radius: float) -> np.ndarray:
    """(n + 2, n + 2) signed distance (cells) of the cell centres (i - 1/2, j - 1/2) to a circle
    of ``radius`` (cells) centred in the box."""
    x = np.arange(n + 2) - 0.5 - 0.5 * n
    return np.hypot(x[:, None], x[None, :]) - radius


def periodic_array(
    eps: np.ndarray, tau: float, reynolds: float, width: float, drag_guess: float,
    tol: float = 1e-4, max_steps: int = 400_000, collision: str = "trt",
) -> StokesResult:  # fmt: skip
    """Steady Stokes flow through the periodic array of one body of solid fraction ``eps``
    ((L + 2, L + 2), ghosts included; cells with eps > 0 are the body's) at relaxation time
    ``tau``, driven so that the Reynolds number U ``width`` / nu is about ``reynolds`` (g from
    ``drag_guess`` of F / (mu U)), started from the uniform stream of that U. Steps in blocks of the slowest relaxation
    time, L^2 / (nu min(drag_guess, 4 pi^2)), until U changes by less than ``tol`` (relative)
    over a block."""
    n = eps.shape[0] - 2
    if eps.shape != (n + 2, n + 2):
        raise ValueError(f"eps shape {eps.shape}: must be square (L + 2, L + 2)")
    if not 0 < reynolds <= 1:
        raise ValueError(f"reynolds = {reynolds}: the Stokes check needs 0 < Re <= 1")
    if not 0 < tol < 1:
        raise ValueError(f"tol = {tol}: must be in (0, 1)")
    nu = (tau - 0.5) / 3.0
    u_aim = reynolds * nu / width
    g = drag_guess * nu * u_aim / (n * n)
    lat = Lattice(n, n, tau, (u_aim, 0.0), collision=collision, body_force=(g, 0.0))
    lat.B[...] = psm_weight(eps, tau)
    body = eps > 0
    owner = np.where(body, 0, -1)
    block = max(int(n * n / (nu * min(drag_guess, 4 * np.pi**2))), 50)
    t0 = time.process_time()
    u_prev, change = np.inf, np.inf
    while lat.steps < max_steps:
        for _ in range(block):
            lat.step()
        lat._ghosts()
        u = float(lat.momentum()[..., 0].sum() / lat.density().sum())
        change = abs(u - u_prev) / abs(u)
        u_prev = u
        if change < tol:
            break
    cpu = time.process_time() - t0
    if not np.isfinite(u_prev):
        raise FloatingPointError(f"Stokes array: U not finite after {lat.steps} steps")
    fobj = float(link_loads(_owned(eps, owner), lat.F, 1)[0][0])
    inner = (slice(1, -1), slice(1, -1))
    b_body = float(lat.B[inner][body[inner]].sum())
    fluid_weight = float((1.0 - lat.B[inner]).sum())
    force = fobj + g * b_body
    return StokesResult(
        drag=force / (nu * u_prev),
        force=force,
        velocity=u_prev,
        balance=(fobj - g * fluid_weight) / (g * n * n),
        reynolds=u_prev * width / nu,
        steps=lat.steps,
        change=change,
        cpu=cpu,
    )


def _owned(eps: np.ndarray, owner: np.ndarray):  # an Outline of one body at rest
    from ..model.immersed import Outline

    z = np.zeros(eps.shape)
    return Outline(eps, owner, np.zeros((*eps.shape, 2)), z, z)


def circle(box: int, fraction: float, tau: float = 1.0, reynolds: float = 0.05,
           tol: float = 1e-4, collision: str = "trt") -> StokesResult:  # fmt: skip
    """The circle of solid fraction ``fraction`` in a box of ``box`` cells (radius
    box sqrt(c / pi) cells, centred on a cell corner), see :func:`periodic_array`;
    Re = U D / nu."""
    radius = box * np.sqrt(fraction / np.pi)
    eps = np.clip(0.5 - _signed_distance_circle(box, radius), 0.0, 1.0)
    return periodic_array(eps, tau, reynolds, 2 * radius, sangani_acrivos(fraction), tol,
                          collision=collision)  # fmt: skip


class StokesSI(NamedTuple):
    drag: float  # F / (mu U) from the SI values (-)
    force: float  # F per unit depth (N/m)
    velocity: float  # U (m/s)
    viscosity: float  # mu (Pa s)


def circle_si(config: Config, box: int, fraction: float, reynolds: float = 0.05,
              tol: float = 1e-4) -> StokesSI:  # fmt: skip
    """The circle of :func:`circle` on the coupled swimmer's grid and scaling
    (driver/coupled.py ``flow_grid``: cell dx, step dt, relaxation time and force per lattice
    unit from ``config``), its drag and velocity converted to SI as the coupling converts a link's
    load (per unit depth: the flow grid's force over the body height 2a)."""
    from ..driver.coupled import flow_grid

    g = flow_grid(config)
    r = circle(box, fraction, g.tau, reynolds, tol)
    force = r.force * g.force / (2.0 * config.body.semi_height)
    u = r.velocity * g.dx / g.dt
    mu = config.fluid.viscosity
    return StokesSI(force / (mu * u), force, u, mu)


def link(box: int, length: float, half_width: float, broadside: bool, tau: float = 1.0,
         reynolds: float = 0.05, tol: float = 1e-4) -> StokesResult:  # fmt: skip
    """The chain's link outline (model/immersed.py: a rectangle ``length`` x 2 ``half_width``
    cells) across the stream (``broadside``) or along it, in a box of ``box`` cells, see
    :func:`periodic_array`; Re = U w / nu with w the link's width across the stream."""
    if not 0 < 2 * half_width <= length < box:
        raise ValueError(
            f"link {length} x {2 * half_width} cells in box {box}: needs 0 < 2 half_width <= "
            "length < box"
        )
    z = np.zeros(1)
    phi = np.array([0.5 * np.pi if broadside else 0.0])
    o = outline((box + 2, box + 2), 0.0, 1.0, np.array([0.5 * box]), np.array([0.5 * box]),
                phi, z, z, z, float(length), np.array([float(half_width)]))  # fmt: skip
    width = length if broadside else 2 * half_width
    guess = sangani_acrivos(equivalent_fraction(box, length, half_width))
    return periodic_array(o.eps, tau, reynolds, width, guess, tol)


def equivalent_fraction(box: int, length: float, half_width: float) -> float:
    """Solid fraction of the link's equivalent circle, radius (length / 2 + half_width) / 2 (the
    mean of the semi-axes, as for the towed link's Oseen drag), in a box of ``box`` cells."""
    r = 0.5 * (0.5 * length + half_width)
    return float(np.pi * r * r / box**2)


def effective_radius(drag: float, box: int) -> float:
    """The radius (cells) of the circle whose exact F / (mu U) in a box of ``box`` cells is
    ``drag``: the outline's hydrodynamic radius (nan outside the expansion's range)."""
    from scipy.optimize import brentq

    def gap(r: float) -> float:
        return sangani_acrivos(np.pi * r * r / box**2) - drag

    lo, hi = 1e-3 * box, box * np.sqrt(0.2 / np.pi) * (1 - 1e-12)
    if not gap(lo) < 0 < gap(hi):
        return float("nan")
    return float(brentq(gap, lo, hi))


def observed_order(values: list[float], ratio: float) -> tuple[float, float]:
    """(observed order, Richardson-extrapolated value) of three values on grids refined by
    ``ratio``; (nan, nan) if the differences do not shrink monotonically."""
    study = three_grid(values[0], values[1], values[2], ratio)
    if study["behaviour"] != "monotone":
        return float("nan"), float("nan")
    return float(study["order"]), float(study["extrapolated"])


def circle_study(fraction: float, boxes: list[int], tau: float, reynolds: float,
                 tol: float) -> list[dict]:  # fmt: skip
    """One row per grid of the circle at ``fraction``, with the exact value, the error and the
    hydrodynamic radius's shift (cells) and the orders of :func:`_orders`."""
    exact = sangani_acrivos(fraction)
    rows = []
    for n in boxes:
        r = circle(n, fraction, tau, reynolds, tol)
        radius = n * np.sqrt(fraction / np.pi)
        rows.append({"case": "circle", "box": n, "diameter": 2 * radius, "fraction": fraction,
                     "tau": tau, **r._asdict(), "exact": exact, "error": r.drag / exact - 1,
                     "radius_shift": effective_radius(r.drag, n) - radius})  # fmt: skip
    _orders(rows, boxes)
    return rows


def link_study(boxes: list[int], aspect: float, box_over_length: float, tau: float,
               reynolds: float, tol: float,
               orientations: tuple[str, ...] = ("broadside", "edgewise")) -> list[dict]:  # fmt: skip
    """The link of length box / ``box_over_length`` and half-width length / (2 ``aspect``)
    cells, in each of ``orientations`` on each grid, against the equivalent circle's exact
    value; with both, the edgewise rows also carry the broadside / edgewise drag ratio."""
    rows = []
    for broadside in (o == "broadside" for o in orientations):
        part = []
        for n in boxes:
            h = n / box_over_length
            b = 0.5 * h / aspect
            r = link(n, h, b, broadside, tau, reynolds, tol)
            exact = sangani_acrivos(equivalent_fraction(n, h, b))
            part.append({"case": "broadside" if broadside else "edgewise", "box": n,
                         "length": h, "half_width": b, "tau": tau, **r._asdict(),
                         "exact": exact, "error": r.drag / exact - 1})  # fmt: skip
        _orders(part, boxes)
        rows += part
    if len(orientations) == 2:
        for nb, ne in zip(rows[: len(boxes)], rows[len(boxes) :], strict=True):
            ne["normal_over_tangential"] = nb["drag"] / ne["drag"]
    return rows


def _orders(rows: list[dict], boxes: list[int]) -> None:
    """On grids refined by a constant ratio: per row from the third on, the observed order and
    the extrapolated F / (mu U) of it and the two coarser rows (:func:`observed_order`); per row
    from the second on, the order of the error against the exact value."""
    ratios = [b1 / b0 for b0, b1 in itertools.pairwise(boxes)]
    if not ratios or max(ratios) - min(ratios) > 1e-9:
        return
    q = ratios[0]
    for i in range(1, len(rows)):
        e0, e1 = abs(rows[i - 1]["error"]), abs(rows[i]["error"])
        rows[i]["order_exact"] = float(np.log(e0 / e1) / np.log(q)) if e1 > 0 else float("nan")
        if i >= 2:
            p, k = observed_order([r["drag"] for r in rows[i - 2 : i + 1]], q)
            rows[i]["order"], rows[i]["extrapolated"] = p, k


def main() -> None:
    ap = ArgumentParser(
        description=" ".join(__doc__.split("\n\n")[0].split()),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    ap.add_argument("case", choices=["circle", "link"])
    ap.add_argument("--fraction", type=float, default=0.05, help="circle: solid fraction c")
    ap.add_argument("--box", type=int, nargs="+", default=[32, 48, 72], help="box side, cells")
    ap.add_argument("--tau", type=float, default=1.0, help="lattice relaxation time")
    ap.add_argument("--reynolds", type=float, default=0.05, help="U x width / nu")
    ap.add_argument("--tol", type=float, default=1e-4, help="steady: change of U per block")
    ap.add_argument("--aspect", type=float, default=16 / 3, help="link: length / width")
    ap.add_argument("--box-over-length", type=float, default=3.0, help="link: box / length")
    ap.add_argument("--orientation", choices=["broadside", "edgewise", "both"], default="both")
    a = ap.parse_args()
    both = ("broadside", "edgewise")
    which = both if a.orientation == "both" else (a.orientation,)
    try:
        if min(a.box) < MIN_BOX:
            raise ValueError(f"--box = {min(a.box)}: allowed >= {MIN_BOX} cells")
        if a.case == "circle":
            rows = circle_study(a.fraction, a.box, a.tau, a.reynolds, a.tol)
        else:
            rows = link_study(a.box, a.aspect, a.box_over_length, a.tau, a.reynolds, a.tol, which)
    except ValueError as err:  # an input refused: one line, exit 2
        ap.error(str(err))
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
