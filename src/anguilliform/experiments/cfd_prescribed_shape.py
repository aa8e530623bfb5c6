"""A self-propelled 2-D anguilliform swimmer of prescribed body shape on the lbmpy flow
(docs/fluid_validation.md): the validation of the engine and immersed-outline approach of
``fluid.model = "navier_stokes"`` against published self-propelled speeds.

The midline shape in the body frame is imposed (:mod:`~anguilliform.model.midline`: Carling et
al. 1998 kinematics and body); only the rigid motion (x, y, theta) of the body frame is free.
Body density = water density. Each lattice step:

1. the body's outline at t^n (:func:`~anguilliform.model.immersed.tube_outline`): solid
   fraction eps and deformation velocity u_def on the cells;
2. the fluid-momentum projection of constraint-based immersed boundary methods (Sharma &
   Patankar 2005; Bhalla et al. 2013, their eqs. for U_r and W_r): the rigid velocity (U, V,
   Omega) is the one whose linear and angular momentum over the body region (cells weighted by
   eps rho, the velocity of the populations entering this step's collision) equal those of the
   fluid there less the deformation velocity's, i.e. the weighted least-squares rigid fit to
   u - u_def (a 3 x 3 solve);
3. the body velocity u_b = U + Omega x r + u_def is the PSM object velocity
   (:mod:`~anguilliform.model.flow`); one engine step;
4. the body frame moves by (U, V, Omega) dt.

The body is not integrated by Newton's law with the fluid's force: its velocity is a weighted
average of the fluid velocity, so the water's added mass (larger than the body's in 2-D at
density ratio 1, where explicit m a = F_fluid diverges) enters nowhere as a lagged force.

Lattice units inside (cell dx = 1, step dt = 1); the results are in body lengths L and periods T.
Reynolds number Re = L^2 / (T nu) (Carling et al.; Kern & Koumoutsakos), lattice viscosity
nu_lat = N c / Re for N cells per L and wave speed c = L/T in lattice units.

    python -m anguilliform.experiments.cfd_prescribed_shape     # the Re = 7142 three-grid study
"""

from __future__ import annotations

import json
import sys
import time
from typing import NamedTuple

import numpy as np

from .._io import ArgumentParser
from ..analysis.grid_convergence import SAFETY_FACTOR, observed_order
from ..model.flow import COLLISIONS, SOLID_COLLISIONS, Lattice, psm_weight
from ..model.immersed import Outline, tube_outline
from ..model.midline import AMPLITUDE, BODIES, midline

__all__ = [
    "PrescribedSwimmer",
    "SwimResult",
    "observed_order",
    "reynolds_from_tail_speed",
    "richardson",
    "swim",
]

MAX_LATTICE_SPEED = 0.2  # largest boundary speed allowed (dx/dt; Mach 0.35)


class SwimResult(NamedTuple):
    cells: int  # N, cells per body length
    reynolds: float  # L^2 / (T nu) (-)
    cycles: int
    cycle_speed: list[float]  # forward distance per cycle, each cycle (L per T)
    speed: float  # mean of the last two cycles (L/T); = slip U/V since the wavelength is L
    lateral_speed: float  # |mean lateral velocity| over the last two cycles (L/T)
    heading: float  # final heading of the body frame (rad; 0 = initial, swimming to -x)
    momentum_drift: float  # max |total lattice momentum| / (body mass L/T) (-); round-off
    #                        without a sponge, else the momentum the sponge took out
    cpu: float  # CPU time (s; the machine shared)
    steps: int


class PrescribedSwimmer:
    """The swimmer and its flow: ``cells`` N per body length, ``reynolds`` L^2/(T nu),
    ``wave_speed`` c = L/T in lattice units (the tail moves at up to about 1.3 c), a periodic
    box ``box`` (length, width) in L with a sponge ``sponge`` L wide at its x ends (0: none),
    ``direction`` +1 the wave head to tail (forward), -1 reversed, ``collision`` the lattice's
    collision operator (model/flow.py COLLISIONS: "trt" or "cumulant"), ``body`` the outline
    (model/midline.py BODIES: "eel2d", IBAMR's, or "cup3d")."""

    def __init__(
        self, cells: int, reynolds: float, wave_speed: float = 0.08,
        box: tuple[float, float] = (4.0, 2.0), sponge: float = 0.4, direction: float = 1.0,
        weighting: str = "fraction", collision: str = "trt", solid_collision: int = 1,
        body: str = "eel2d",
    ):  # fmt: skip
        if not 8 <= cells <= 1024:
            raise ValueError(f"cells = {cells} per body length outside [8, 1024]")
        if not 0 < wave_speed <= 0.12:
            raise ValueError(f"wave_speed = {wave_speed} dx/dt outside (0, 0.12]")
        if not reynolds > 0:
            raise ValueError(f"reynolds = {reynolds} must be > 0")
        if not (box[0] >= 1.5 and box[1] >= 0.5):
            raise ValueError(f"box = {box} L: needs length >= 1.5 and width >= 0.5")
        if not 0 <= sponge < 0.25 * box[0]:
            raise ValueError(f"sponge = {sponge} L outside [0, box length / 4)")
        if body not in BODIES:
            raise ValueError(f"body = {body!r}: one of {BODIES}")
        self.body = body
        if weighting not in ("fraction", "noble"):
            raise ValueError(f"weighting = {weighting!r}: 'fraction' or 'noble'")
        self.weighting = weighting
        if direction not in (1.0, -1.0):
            raise ValueError(f"direction = {direction}: +1 or -1")
        self.n, self.c, self.re, self.direction = int(cells), float(wave_speed), reynolds, direction
        self.period = self.n / self.c  # steps per cycle
        nu = self.n * self.c / reynolds
        self.lat = Lattice(
            int(round(box[0] * cells)), int(round(box[1] * cells)), 3 * nu + 0.5,
            collision=collision, solid_collision=solid_collision,
        )  # fmt: skip
        nx, ny = self.lat.nx, self.lat.ny
        self.s = np.linspace(0.0, 1.0, 4 * self.n + 1)  # midline samples, dx/4 apart
        self.target = 0.35 * nx  # the centroid's place in the window (cells)
        self.x0 = 0.0  # window offset (cells)
        self.pos = np.array([self.target, 0.5 * ny, 0.0])  # centroid x, y (cells), heading
        self.vel = np.zeros(3)  # U, V (dx/dt), Omega (rad/step)
        self.t = 0  # steps
        x = np.arange(nx + 2) - 0.5
        xs = np.minimum(x, nx - x) / max(sponge * cells, 1e-9)
        sp = np.where(xs < 1, 0.5 * (1 - xs) ** 2, 0.0) if sponge > 0 else 0.0 * x
        self.sponge = sp[:, None] * np.ones(ny + 2)
        self.lat.B[...] = self.sponge
        self.box = (slice(1, 1), slice(1, 1))  # the body's sub-grid (ghost-layer indices)
        self.mass = float(np.sum(self.outline().eps))  # body mass (lattice density 1)

    def outline(self) -> Outline:
        """The body's cells at the current step with u_b = rigid + deformation (dx/dt), on the
        sub-grid ``self.box`` around the body (set here)."""
        sh = midline(self.s, self.t / self.period, self.direction, self.body)
        n, (cx, cy, th), (uu, vv, om) = self.n, self.pos, self.vel
        c, s = np.cos(th), np.sin(th)
        qx, qy = n * (c * sh.x - s * sh.y), n * (s * sh.x + c * sh.y)  # rotated, cells
        ux = uu - om * qy + self.c * (c * sh.u - s * sh.v)
        uy = vv + om * qx + self.c * (s * sh.u + c * sh.v)
        px, py, pad = cx + qx, cy + qy, n * float(sh.b.max()) + 3
        i0 = max(int(np.floor(px.min() - pad - self.x0)), 1)
        i1 = min(int(np.ceil(px.max() + pad - self.x0)) + 1, self.lat.nx + 1)
        j0 = max(int(np.floor(py.min() - pad)), 1)
        j1 = min(int(np.ceil(py.max() + pad)) + 1, self.lat.ny + 1)
        self.box = (slice(i0, i1), slice(j0, j1))
        return tube_outline((i1 - i0, j1 - j0), self.x0 + i0, 1.0, px, py - j0, ux, uy,
                            om + sh.theta_dot / self.period, n * sh.b)  # fmt: skip

    def step(self) -> None:
        """Steps 1-4 of the module docstring."""
        lat, prev = self.lat, self.box
        o = self.outline()
        b = o.eps if self.weighting == "fraction" else psm_weight(o.eps, lat.tau)
        old, self.vel = self.vel, self.project(o, b)
        if not np.all(np.isfinite(self.vel)):
            raise FloatingPointError(f"non-finite rigid velocity at step {self.t}")
        inside = (o.eps > 0)[..., None]
        ub = np.where(inside, o.u + self.rigid(self.vel - old), 0.0)  # rigid part replaced
        umax = float(np.abs(ub).max())
        if umax > MAX_LATTICE_SPEED:
            raise FloatingPointError(
                f"body speed {umax:.3g} dx/dt at step {self.t} exceeds {MAX_LATTICE_SPEED}"
            )
        lat.B[prev], lat.ub[prev] = self.sponge[prev], 0.0
        lat.B[self.box] = np.maximum(b, self.sponge[self.box])
        lat.ub[self.box] = ub
        lat.step()
        self.pos = self.pos + self.vel
        self.t += 1
        k = int(np.floor(self.pos[0] - self.x0 - self.target + 0.5))
        if k:
            lat.roll(k)
            self.x0 += k

    def arms(self) -> tuple[np.ndarray, np.ndarray]:
        """Lever arms x, y (cells) from the centroid of the cells of ``self.box``."""
        bx, by = self.box
        x = self.x0 + np.arange(bx.start, bx.stop) - 0.5 - self.pos[0]
        y = np.arange(by.start, by.stop) - 0.5 - self.pos[1]
        return np.broadcast_to(x[:, None], (x.size, y.size)), np.broadcast_to(y, (x.size, y.size))

    def rigid(self, v: np.ndarray) -> np.ndarray:
        """The rigid velocity field (U - Omega ry, V + Omega rx) on ``self.box``, (.., .., 2)."""
        rx, ry = self.arms()
        return np.stack([v[0] - v[2] * ry, v[1] + v[2] * rx], axis=-1)

    def project(self, o: Outline, b: np.ndarray) -> np.ndarray:
        """(U, V, Omega): the rigid motion whose linear and angular momentum over the body
        region, cells weighted by the PSM weight B rho, equal the fluid's there (the velocity
        entering this step's collision) less the deformation velocity's. The PSM solid
        collision changes a cell's momentum by B rho (u_b - u), so these weights make the net
        force and torque of the step on the fluid zero: fluid + body momentum is conserved."""
        bx, by = self.box
        rho, mom = self.lat.incoming(bx.start, bx.stop, by.start, by.stop)
        m = b > 0
        w = (b * rho)[m]
        u = mom[m] / rho[m][:, None]
        rx, ry = (r[m] for r in self.arms())
        ud = (o.u - self.rigid(self.vel))[m]  # the deformation velocity on the cells
        fx, fy = u[:, 0] - ud[:, 0], u[:, 1] - ud[:, 1]
        a = np.array([
            [w.sum(), 0.0, -(w * ry).sum()],
            [0.0, w.sum(), (w * rx).sum()],
            [-(w * ry).sum(), (w * rx).sum(), (w * (rx * rx + ry * ry)).sum()],
        ])  # fmt: skip
        rhs = np.array([(w * fx).sum(), (w * fy).sum(), (w * (rx * fy - ry * fx)).sum()])
        return np.linalg.solve(a, rhs)

    def momentum(self) -> np.ndarray:
        """Total momentum of the lattice (fluid and body region), (2,) lattice units."""
        return self.lat.momentum().sum(axis=(0, 1))


def swim(
    cells: int, reynolds: float, cycles: int = 6, wave_speed: float = 0.08,
    box: tuple[float, float] = (4.0, 2.0), sponge: float = 0.4, direction: float = 1.0,
    weighting: str = "fraction", progress: bool = False, collision: str = "trt",
    solid_collision: int = 1, body: str = "eel2d",
) -> SwimResult:  # fmt: skip
    """Run the swimmer from rest for ``cycles`` periods (parameters of
    :class:`PrescribedSwimmer`); the centroid is sampled at every period's end."""
    if cycles < 1:
        raise ValueError(f"cycles = {cycles} must be >= 1")
    t0 = time.process_time()
    sw = PrescribedSwimmer(
        cells, reynolds, wave_speed, box, sponge, direction, weighting, collision, solid_collision,
        body,
    )  # fmt: skip
    marks = [sw.pos.copy()]
    drift, last = 0.0, []
    scale = sw.mass * sw.c
    for k in range(1, cycles + 1):
        while sw.t < round(k * sw.period):
            sw.step()
            if k > cycles - 2:
                last.append(sw.vel[:2].copy())
            if sw.t % 50 == 0:
                drift = max(drift, float(np.abs(sw.momentum()).max()) / scale)
        marks.append(sw.pos.copy())
        if progress:
            d = marks[-1] - marks[-2]
            print(f"N={cells} Re={reynolds:g} cycle {k}: {np.hypot(d[0], d[1]) / sw.n:.4f} L "
                  f"heading {sw.pos[2]:.3f} cpu {time.process_time() - t0:.0f} s",
                  file=sys.stderr, flush=True)  # fmt: skip
    p = np.array(marks)
    d, th = np.diff(p[:, :2], axis=0), 0.5 * (p[1:, 2] + p[:-1, 2])
    fwd = -(d[:, 0] * np.cos(th) + d[:, 1] * np.sin(th)) / sw.n  # L per cycle, towards the head
    v = np.array(last).mean(axis=0) / sw.c
    lateral = abs(float(-v[0] * np.sin(p[-1, 2]) + v[1] * np.cos(p[-1, 2])))
    return SwimResult(
        sw.n, float(reynolds), cycles, [float(f) for f in fwd], float(fwd[-2:].mean()),
        lateral, float(p[-1, 2]), drift, time.process_time() - t0, sw.t,
    )  # fmt: skip


def reynolds_from_tail_speed(re_tail: float, amplitude: float = AMPLITUDE) -> float:
    """Re = L^2/(T nu) (-) from a Reynolds number ``re_tail`` = V L/nu on the tail's peak lateral
    speed V = 2 pi a L/T of the sine wave, ``amplitude`` a the tail amplitude (L): re_tail/(2 pi a).
    IBAMR's eel2d input (Re = 5609, MU = 0.785/Re, 0.785 = 0.125 x 6.28) is Re = 7142 here."""
    if not (np.isfinite(re_tail) and re_tail > 0):
        raise ValueError(f"re_tail = {re_tail} must be finite and > 0")
    if not 0 < amplitude <= 0.5:
        raise ValueError(f"amplitude = {amplitude} L outside (0, 0.5]")
    return float(re_tail) / (2.0 * np.pi * amplitude)


def richardson(
    coarse: float, medium: float, fine: float, ratio: float
) -> tuple[float, float, float]:
    """(p, f_inf, gci): the observed order of three grids refined by ``ratio``, the Richardson
    extrapolation f_inf = f_fine + (f_fine - f_medium) / (ratio^p - 1) and Roache's
    grid-convergence index of the fine grid with the safety factor 1.25 of a three-grid study,
    as an absolute band 1.25 |f_fine - f_medium| / (ratio^p - 1) (same unit as f); nan when the
    differences are not monotone."""
    p = observed_order(coarse, medium, fine, ratio)
    if not np.isfinite(p):
        return p, float("nan"), float("nan")
    e = (fine - medium) / (ratio**p - 1.0)
    return p, fine + e, SAFETY_FACTOR * abs(e)


def main() -> None:
    ap = ArgumentParser(
        description=__doc__.split("\n")[0],
        epilog="The defaults are the Re = 7142 three-grid study of docs/fluid_validation.md "
        "(cumulant collision, solid collision 2: stable there on 64-144 cells per length; "
        "TRT with solid collision 1, the swim() defaults, blows up there on every grid up to 144).",
    )
    ap.add_argument("--cells", type=int, nargs="+", default=[64, 96, 144], help="N per length")
    ap.add_argument("--reynolds", type=float, default=7142.0, help="L^2/(T nu)")
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--wave-speed", type=float, default=0.08, help="L/T in dx/dt")
    ap.add_argument("--box", type=float, nargs=2, default=[4.0, 2.0], help="length width (L)")
    ap.add_argument("--sponge", type=float, default=0.4, help="width at each x end (L)")
    ap.add_argument("--reverse", action="store_true", help="wave tail to head")
    ap.add_argument("--weighting", choices=["fraction", "noble"], default="fraction")
    ap.add_argument("--body", choices=list(BODIES), default="eel2d", help="the outline b(s)")
    ap.add_argument("--collision", choices=list(COLLISIONS), default="cumulant")
    ap.add_argument(
        "--solid-collision", type=int, choices=list(SOLID_COLLISIONS), default=2,
        help="lbmpy's PSM solid collision (PSMConfig.solid_collision)",
    )  # fmt: skip
    a = ap.parse_args()
    rows = []
    for n in a.cells:
        try:
            r = swim(n, a.reynolds, a.cycles, a.wave_speed, tuple(a.box), a.sponge,
                     -1.0 if a.reverse else 1.0, a.weighting, progress=True,
                     collision=a.collision, solid_collision=a.solid_collision,
                     body=a.body)  # fmt: skip
        except FloatingPointError as err:  # the engine's instability: report it, go on
            print(json.dumps({"cells": n, "reynolds": a.reynolds, "unstable": str(err)}))
            continue
        except ValueError as err:  # an input refused before the grid's run: one line, exit 2
            ap.error(str(err))
        rows.append(r)
        print(json.dumps({**r._asdict(), "body": a.body}), flush=True)
    if len(rows) == 3 == len(a.cells):
        ratio = rows[1].cells / rows[0].cells
        same = abs(rows[2].cells / rows[1].cells - ratio) < 1e-9  # a constant refinement ratio
        f = [r.speed for r in rows]
        p, f_inf, gci = richardson(f[0], f[1], f[2], ratio) if same else (float("nan"),) * 3
        print(json.dumps({"observed_order_speed": p, "ratio": ratio, "extrapolated_speed": f_inf,
                          "gci_fine": gci}))  # fmt: skip


if __name__ == "__main__":
    main()
