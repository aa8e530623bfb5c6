"""The water's energy and momentum budgets of a run in Navier-Stokes water, accumulated flow step
by flow step on the lattice (docs/fluid.md, "Budgets").

lbmpy's sweep streams (pulls) and then collides; per cell the collision removes the momentum F of
the object force field (body and sponge cells, :mod:`~anguilliform.model.flow`) and conserves
mass, so its change of the cell's kinetic energy |m|^2 / (2 rho) is exactly -F . u_bar with
u_bar = (m_post + F / 2) / rho, m_post the momentum after the step. Streaming changes the kinetic
energy by advection (zero in sum over the periodic box), viscous dissipation and the lattice's
non-hydrodynamic exchanges. Per step, in SI (J):

- work into the water, -sum F . u_b over the body's cells (u_b the body velocity there; equal to
  the link loads' power at the flow step's body velocities);
- boundary dissipation, -sum F . (u_b - u_bar) over the body's cells: what the partially
  saturated cells' penalty dissipates where the water does not move with the wall (the
  under-resolved part of the boundary layer);
- sponge removal, sum F . u_bar over the sponge's cells;
- viscous dissipation, sum (1 - B) 2 rho nu S:S over the cells, weighted by the fluid
  collision's share 1 - B (B the PSM weight: 0 in the water, 1 in the covered cells, whose
  non-equilibrium stress the solid collision keeps rather than relaxes), with the strain rate
  from the non-equilibrium populations of the pre-collision state, S = -3 Pi_neq / (2 rho tau)
  (lattice units; exact for the shear wave, tests/test_cfd_runs.py);
- interior dissipation, sum B 2 rho nu S:S over the cells with solid collision 2 under the TRT
  collision: its share B of a cell relaxes the non-equilibrium populations at the rate
  lbmpy's solid collision 2 takes, the method's first relaxation rate (f^eq(u_b) + (1 -
  omega_0)(f - f^eq(u))), which for TRT is the density moment's even rate, the shear rate
  1/tau: the water the body's outline holds, strained where the links' velocities meet,
  dissipates as water does, paid by the body's work. Under the cumulant collision omega_0 is
  the conserved density's rate 0, so solid collision 2 keeps the non-equilibrium part; solid
  collisions 1 and 3 reflect it and keep its stress: nothing to count (zero) in all of these.

The residual W - dKE - D_visc - D_int - D_b - E_sponge is the lattice's non-hydrodynamic loss (energy
into and out of the ghost moments, mostly where cells change from solid to fluid as the body
moves); momentum: the water's momentum sum m_post and the sponge's impulse sum F.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..model.flow import C

if TYPE_CHECKING:
    from .coupled import CoupledRun

__all__ = [
    "BUDGET_VARIABLES",
    "Budget",
    "dissipation_density",
    "fluid_dissipation",
    "interior_dissipation",
    "interior_relaxes",
    "pulled",
    "viscous_dissipation",
]

#: dataset variable -> (units, long name); the energies cumulative from the run's start (J)
BUDGET_VARIABLES = {
    "water_kinetic_energy": ("J", "kinetic energy of the water (per depth times 2a)"),
    "water_momentum_x": ("kg m s-1", "momentum of the water, x"),
    "water_momentum_y": ("kg m s-1", "momentum of the water, y"),
    "work_to_water": ("J", "work done on the water by the body's cells since t = 0"),
    "work_to_water_chain": ("J", "work of the link loads on the water since t = 0 (chain side)"),
    "viscous_dissipation": ("J", "viscous dissipation 2 mu S:S in the water since t = 0"),
    "interior_dissipation": (
        "J",
        "viscous dissipation of the solid share (body and sponge cells) since t = 0",
    ),
    "boundary_dissipation": ("J", "dissipation of the immersed boundary's penalty since t = 0"),
    "sponge_energy": ("J", "kinetic energy removed by the sponge since t = 0"),
    "sponge_impulse_x": ("N s", "momentum removed by the sponge since t = 0, x"),
    "sponge_impulse_y": ("N s", "momentum removed by the sponge since t = 0, y"),
}


def pulled(f: np.ndarray) -> np.ndarray:
    """The pre-collision populations (nx, ny, 9) of the step that starts from ``f`` (nx + 2,
    ny + 2, 9): each population pulled from its upstream neighbour, periodic ghosts filled."""
    g = f.copy()
    g[0], g[-1] = g[-2], g[1]
    g[:, 0], g[:, -1] = g[:, -2], g[:, 1]
    out = np.empty((g.shape[0] - 2, g.shape[1] - 2, 9))
    for q in range(9):
        cx, cy = C[q]
        out[..., q] = g[1 - cx : g.shape[0] - 1 - cx, 1 - cy : g.shape[1] - 1 - cy, q]
    return out


def dissipation_density(fp: np.ndarray, tau: float) -> np.ndarray:
    """2 rho nu S:S (...) of each cell (lattice units, energy per step) of the pre-collision
    populations fp (..., 9): S = -3 Pi_neq / (2 rho tau), nu = (tau - 1/2) / 3, Pi_neq = sum_q
    c c f less the equilibrium's second moment rho / 3 I + rho u u (exact for the D2Q9
    equilibrium)."""
    rho = fp.sum(-1)
    mx, my = fp @ C[:, 0], fp @ C[:, 1]
    pxx = fp @ (C[:, 0] ** 2) - rho / 3.0 - mx * mx / rho
    pyy = fp @ (C[:, 1] ** 2) - rho / 3.0 - my * my / rho
    pxy = fp @ (C[:, 0] * C[:, 1]) - mx * my / rho
    s2 = (9.0 / (4.0 * tau**2)) * (pxx**2 + pyy**2 + 2.0 * pxy**2) / rho**2
    return 2.0 * rho * (tau - 0.5) / 3.0 * s2


def viscous_dissipation(fp: np.ndarray, tau: float, weight: np.ndarray | float = 1.0) -> float:
    """sum weight 2 rho nu S:S (lattice units, energy per step) of the pre-collision populations
    fp (..., 9), ``weight`` (...) each cell's share (-): :func:`dissipation_density`."""
    return float(np.sum(weight * dissipation_density(fp, tau)))


def fluid_dissipation(f: np.ndarray, B: np.ndarray, tau: float) -> float:
    """The water's viscous dissipation (lattice units, energy per step) of the step that starts
    from ``f`` (nx + 2, ny + 2, 9) with the PSM weights ``B`` (nx + 2, ny + 2): each cell's
    2 rho nu S:S times the fluid collision's share 1 - B (the covered cells, B = 1, are solid:
    lbmpy's solid collision 1 keeps their non-equilibrium stress instead of relaxing it)."""
    return viscous_dissipation(pulled(f), tau, 1.0 - B[1:-1, 1:-1])


def interior_relaxes(collision: str, solid_collision: int) -> bool:
    """Whether lbmpy's solid collision relaxes the covered share's stress at the shear rate
    1/tau: solid collision 2 with the TRT collision only (its rate is the method's first
    relaxation rate, 1/tau for TRT, 0 for the cumulant method's conserved density)."""
    return solid_collision == 2 and collision == "trt"


def interior_dissipation(
    f: np.ndarray, B: np.ndarray, tau: float, solid_collision: int, collision: str = "trt"
) -> float:
    """The viscous dissipation of the body's share B of the cells (lattice units, energy per
    step) of the step that starts from ``f`` (nx + 2, ny + 2, 9) with the PSM weights ``B``
    (nx + 2, ny + 2): each cell's 2 rho nu S:S times B where the solid collision relaxes the
    stress as the fluid's does (:func:`interior_relaxes`); zero where it keeps it."""
    if not interior_relaxes(collision, solid_collision):
        return 0.0
    return viscous_dissipation(pulled(f), tau, B[1:-1, 1:-1])


class Budget:
    """The budgets' running sums of one run; :meth:`step` after every flow step."""

    def __init__(self, run: CoupledRun, sums: dict[str, float] | None = None):
        self.run = run
        self.f_start = run.lat.f.copy()  # the next step's starting populations
        self.sponge = run.sponge[1:-1, 1:-1] > 0
        self.x0 = run.x0  # the window's offset at the last step's flow step
        self.pose = self._pose()  # links' midpoints and angles at the last step's end
        names = ("work_to_water", "work_to_water_chain", "viscous_dissipation",
                 "interior_dissipation", "boundary_dissipation", "sponge_energy",
                 "sponge_impulse_x", "sponge_impulse_y")  # fmt: skip
        # a restart's sums; a file written before a term existed continues it from zero
        self.sums = {k: 0.0 for k in names} | ({} if sums is None else dict(sums))

    def step(self) -> None:
        """Add the last flow step's terms (SI)."""
        run, g, lat = self.run, self.run.grid, self.run.lat
        energy, impulse = g.force * g.dx, g.force * g.dt
        k = int(round((run.x0 - self.x0) / g.dx))  # cells the window moved after the flow step
        f = np.roll(lat.f[1:-1, 1:-1], k, axis=0) if k else lat.f[1:-1, 1:-1]
        F, ub = lat.F[1:-1, 1:-1], lat.ub[1:-1, 1:-1]
        body = (run.last_outline.eps[1:-1, 1:-1] > 0) & ~self.sponge
        rho = f.sum(-1)
        ubar = (f @ C + 0.5 * F) / rho[..., None]
        s = self.sums
        s["work_to_water"] -= energy * float(np.sum((F * ub).sum(-1)[body]))
        s["boundary_dissipation"] -= energy * float(np.sum((F * (ub - ubar)).sum(-1)[body]))
        s["sponge_energy"] += energy * float(np.sum((F * ubar).sum(-1)[self.sponge & ~body]))
        s["sponge_impulse_x"] += impulse * float(F[..., 0][self.sponge & ~body].sum())
        s["sponge_impulse_y"] += impulse * float(F[..., 1][self.sponge & ~body].sum())
        # fluid_dissipation and interior_dissipation from one stress evaluation
        dens, b = dissipation_density(pulled(self.f_start), g.tau), lat.B[1:-1, 1:-1]
        s["viscous_dissipation"] += energy * float(np.sum((1.0 - b) * dens))
        if interior_relaxes(lat.collision, lat.solid_collision):
            s["interior_dissipation"] += energy * float(np.sum(b * dens))
        pose = self._pose()
        s["work_to_water_chain"] -= float(np.sum(run.loads * (pose - self.pose)))
        self.f_start[...] = lat.f
        self.x0, self.pose = run.x0, pose

    def _pose(self) -> np.ndarray:
        """(3, N) the links' midpoints x, y (m) and angles (rad) now."""
        xm, ym, _, _ = self.run.midpoints(self.run.y)
        return np.array([xm, ym, self.run.sw.unpack(self.run.y)["phi"]])

    def values(self) -> dict[str, float]:
        """The water's kinetic energy (J) and momentum (kg m/s) now, and the running sums."""
        g, f = self.run.grid, self.run.lat.f[1:-1, 1:-1]
        rho, m = f.sum(-1), f @ C
        ke = 0.5 * float(np.sum((m**2).sum(-1) / rho)) * g.force * g.dx
        px, py = (float(m[..., k].sum()) * g.force * g.dt for k in (0, 1))
        return {"water_kinetic_energy": ke, "water_momentum_x": px, "water_momentum_y": py,
                **self.sums}  # fmt: skip
