"""A run in Navier-Stokes water (``fluid.model = "navier_stokes"``, docs/fluid.md "Navier-Stokes
water"): the flow (:mod:`~anguilliform.model.flow`, lbmpy) and the chain (the package's compiled
integrator and right-hand side, every term of it) advanced in an operator-split outer loop.

Each outer step of the flow's fixed dt: (1) the chain's outline at y^n is the flow's boundary
(solid fraction, body velocity; :mod:`~anguilliform.model.immersed`); (2) one engine step gives the
flow's force on every cell; (3) summed per link and scaled to newtons (per unit depth times 2a) it
is frozen, with the stabilisation of :mod:`~anguilliform.model.hydro` (the lagged inertia of the
covered water and of the estimated added mass, which the chain carries implicitly), in the
``hydro`` term; (4) the chain is integrated over [t^n, t^n + dt] by its adaptive method (cut at
the activation's switching times). The window follows the swimmer: when its centre drifts a cell
the periodic flow is shifted by whole cells (exact on the periodic lattice).
"""

from __future__ import annotations

import time as _time
from typing import Any, NamedTuple

import numpy as np

from ..config import Config
from ..model.chain import midpoint_kinematics
from ..model.flow import Lattice, psm_weight, require_engine
from ..model.hydro import outline_water
from ..model.immersed import Outline, link_loads, outline
from ..model.swimmer import Swimmer
from ..numerics.contract import Options
from ..numerics.integrate import METHODS
from ..numerics.policy import solver_method
from ..numerics.status import Status
from .coupled_checks import BODY_CENTRE, MAX_MACH_SPEED, SPONGE, check_box, check_grid, check_step
from .errors import SimulationError
from .plan import segment_breaks

__all__ = ["CoupledRun", "FlowGrid", "flow_grid", "relative_change"]

# Aitken's relaxation factor kept in [0.05, 10]: unbounded it turns negative on fine grids (96
# cells per length and more) and the sub-iterations diverge from the first steps; on coarse grids
# it reaches 5-10 (over-relaxation of a slowly contracting iteration), which the bound keeps
AITKEN_BOUNDS = (0.05, 10.0)


class FlowGrid(NamedTuple):
    nx: int
    ny: int
    dx: float  # cell (m)
    dt: float  # flow step (s)
    tau: float  # relaxation time (-)
    force: float  # newtons per lattice force unit of a cell (rho dx^3 / dt^2 times 2a)


def flow_grid(config: Config) -> FlowGrid:
    """The flow's grid and step from the configuration; a one-line error for an impossible one, a
    box too short for the body and its sponges, an under-resolved body or a grid too large for the
    memory (:mod:`.coupled_checks`)."""
    f, b = config.fluid, config.body
    if f.density <= 0 or f.viscosity <= 0:
        raise ValueError(
            f"fluid.density = {f.density} and fluid.viscosity = {f.viscosity}: navier_stokes "
            "needs both > 0"
        )
    dx = b.length / f.cells_per_length
    nu = f.viscosity / f.density
    dt = f.lattice_viscosity * dx * dx / nu
    nx = int(round(f.box_length * f.cells_per_length))
    ny = int(round(f.box_width * f.cells_per_length))
    scale = f.density * dx**3 / dt**2 * 2.0 * b.semi_height
    check_box(config)
    check_grid(config, nx, ny, dx, dt)
    return FlowGrid(nx, ny, dx, dt, 3.0 * f.lattice_viscosity + 0.5, scale)


def run_grid(config: Config) -> FlowGrid:
    """:func:`flow_grid` and the check of its step against the swimmer's drive
    (:func:`.coupled_checks.check_step`): the grid of a coupled run, refused before any work."""
    g = flow_grid(config)
    check_step(config, g.dx, g.dt)
    return g


class CoupledRun:
    """The state of a coupled run: swimmer, flow, window, the chain's parameters and samples."""

    def __init__(self, config: Config, initial_state: np.ndarray | None = None):
        require_engine()
        self.config, self.sw = config, Swimmer.from_config(config)
        self.grid = g = run_grid(config)
        fl = config.fluid
        self.lat = Lattice(
            g.nx, g.ny, g.tau, collision=fl.collision, solid_collision=fl.solid_collision
        )
        sw = self.sw
        self.y = sw.initial_state() if initial_state is None else np.array(initial_state, float)
        # the body's centre at BODY_CENTRE of the box (it swims towards -x, head first), mid-width
        xm, ym, _, _ = self.midpoints(self.y)
        self.x0 = float(xm.mean() - BODY_CENTRE * g.nx * g.dx)
        self.y_shift = float(0.5 * g.ny * g.dx - ym.mean())
        x = np.arange(g.nx + 2) - 0.5
        xs = np.minimum(x, g.nx - x) / (SPONGE * config.fluid.cells_per_length)
        self.sponge = np.where(xs < 1, 0.5 * (1 - xs) ** 2, 0.0)[:, None] * np.ones(g.ny + 2)
        self.method = METHODS[solver_method(sw)]
        self.atol = sw.atol_vector()
        self.h = g.dt / 4
        self.work = np.zeros(sw.n_state + 2)
        self.breaks = segment_breaks(sw, config.simulation.t_end)
        self.params: dict[bytes, Any] = {}
        self.t = 0.0
        self.prev_v = self.velocities()  # (3, N) vx, vy, omega at the last step
        self.accel = np.zeros((2, 3, sw.n))  # link accelerations (x, y, angular) of the last
        #                                      two steps, newest first
        self.a_lag = self.a_iter = self.accel[0]
        # the covered water's inertia, added back to the flow's force (module hydro); zero with
        # fluid.carry_covered_water: then it stays with the body (heavier by rho 2a 2b h per link)
        self.mc, self.jc = outline_water(sw)
        if config.fluid.carry_covered_water:
            self.mc, self.jc = 0.0 * self.mc, 0.0 * self.jc
        self.loads = np.zeros((3, sw.n))  # flow's true link force x, y (N) and torque (N m)
        self.passes = 0  # sub-iterations the last step took
        self.rel_change = np.inf  # relative_change of its last pass (-)
        self.relaxation: list[float] = []  # Aitken's factor of each pass of the last step

    def midpoints(self, y: np.ndarray) -> tuple[np.ndarray, ...]:
        st = self.sw.unpack(y)
        return midpoint_kinematics(
            st["x1"], st["y1"], st["vx1"], st["vy1"], st["phi"], st["omega"], self.sw.h
        )

    def kernel_params(self, t: float) -> Any:
        stim = (self.sw.activation.stimulus(t) if self.sw.n_act else np.zeros((2, 0))).ravel()
        key = np.ascontiguousarray(stim).tobytes()
        if key not in self.params:
            self.params[key] = self.sw.kernel_args(stim)
        return self.params[key]

    def body_outline(self) -> Outline:
        g, sw = self.grid, self.sw
        xm, ym, vx, vy = self.midpoints(self.y)
        phi, om = sw.unpack(self.y)["phi"], sw.unpack(self.y)["omega"]
        return outline(
            (g.nx + 2, g.ny + 2), self.x0, g.dx, xm, ym + self.y_shift, phi, vx, vy, om, sw.h,
            sw.b_link,
        )  # fmt: skip

    def flow_step(self) -> Outline:
        """Steps (1)-(3) of the module docstring: the flow's loads on the links at y^n."""
        g, sw, lat = self.grid, self.sw, self.lat
        o = self.body_outline()
        scale_u = g.dt / g.dx
        umax = float(np.abs(o.u).max()) * scale_u
        if umax > MAX_MACH_SPEED:
            raise SimulationError(
                f"body speed {umax:.3g} dx/dt at t = {self.t:.6g} s exceeds {MAX_MACH_SPEED}: "
                "raise fluid.cells_per_length or lower fluid.lattice_viscosity",
                self.t, "body speed (lattice units)", None,
            )  # fmt: skip
        lat.B[...] = np.maximum(psm_weight(o.eps, g.tau), self.sponge)
        lat.ub[...] = np.where((o.eps > 0)[..., None], o.u * scale_u, 0.0)
        lat.step()
        fx, fy, tq = link_loads(o, lat.F, sw.n)
        self.loads[0], self.loads[1], self.loads[2] = (
            fx * g.force,
            fy * g.force,
            tq * g.force,  # link_loads' lever arms are in m already
        )
        if not np.all(np.isfinite(self.loads)):
            raise SimulationError(
                f"non-finite flow force at t = {self.t:.6g} s", self.t, "hydrodynamic force", None
            )
        return o

    def stabilise(self, p: Any) -> None:
        """Write the frozen loads into the hydro term: the flow's, plus the covered water's inertia
        (the flow's force on the outline's cells lacks it), plus the lagged inertia that the chain
        carries implicitly (module hydro: isotropic mi, ji and lateral ma): at convergence of the
        sub-iterations the latter cancels, and m a = F_flow + m_covered a."""
        hp, sw = p.terms.hydro, self.sw
        ax, ay, al = self.a_lag
        mu = hp.ma * sw.h
        mi, ji = hp.mi + self.mc, hp.ji + self.jc
        hp.fx[:] = self.loads[0] + mi * ax
        hp.fy[:] = self.loads[1] + mi * ay
        hp.ax[:], hp.ay[:] = ax, ay  # the lateral part, ma h n (n . a), on the current normal
        hp.tau[:] = self.loads[2] + (ji + mu * sw.h**2 / 12.0) * al

    def chain_step(self) -> None:
        """Step (4): the chain over [t, t + dt], cut at the switching times inside."""
        g, sim = self.grid, self.config.simulation
        t1 = self.t + g.dt
        cuts = self.breaks[(self.breaks > self.t + 1e-12) & (self.breaks < t1 - 1e-12)]
        t0 = self.t
        for tb in [*cuts, t1]:
            p = self.kernel_params(0.5 * (t0 + tb))
            self.stabilise(p)
            opts = Options(sim.rtol, self.atol, min(self.h, tb - t0), tb - t0, sim.max_steps)
            out = self.method(t0, tb, self.y, np.array([tb]), opts, self.work, p)
            if out.status != Status.OK or not np.all(np.isfinite(out.y)):
                raise SimulationError(
                    f"chain integration failed ({Status(out.status).name}) at t = {out.t:.6g} s",
                    float(out.t), "chain state", None,
                )  # fmt: skip
            self.y, self.h, t0 = out.y.copy(), max(out.h_last, 1e-12), tb
        v = self.velocities()
        self.a_iter = (v - self.prev_v) / g.dt
        self.prev_v = v
        self.t = t1

    def velocities(self) -> np.ndarray:
        _, _, vx, vy = self.midpoints(self.y)
        return np.array([vx, vy, self.sw.unpack(self.y)["omega"]])

    def follow(self) -> None:
        """Shift the flow by whole cells to keep the body's centre where it started."""
        g = self.grid
        xm = self.midpoints(self.y)[0].mean()
        k = int(np.floor((xm - self.x0) / g.dx - BODY_CENTRE * g.nx + 0.5))
        if k != 0:
            self.lat.roll(k)
            self.x0 += k * g.dx

    def power_to_water(self) -> float:
        """Power the body delivers to the water (W): minus the flow's loads' power on the links."""
        v = self.velocities()
        return -float(np.sum(self.loads * v))

    def step(self) -> None:
        """One outer step. The first pass is explicit: the flow step sees the body at y^n, the
        stabilisation uses the last step's acceleration a^n. Its one-step lag of (I - M) a feeds
        about (I - M) omega^2 dt of negative damping into a mode of frequency omega, so further
        passes (``fluid.coupling_iterations`` in all) repeat the flow step from its saved state
        with the body at the chain's latest iterate of y^{n+1}, and the stabilisation with an
        Aitken-relaxed iterate of the acceleration over the step (the factor bounded by
        AITKEN_BOUNDS): a fixed-point iteration
        towards the implicit coupling, where the estimate I cancels. With
        ``fluid.coupling_tolerance`` > 0 the passes stop once :func:`relative_change` is at or
        below it (``coupling_iterations`` the most)."""
        lat, y0, t0, h0, v0 = self.lat, self.y.copy(), self.t, self.h, self.prev_v
        f0 = lat.f.copy() if self.config.fluid.coupling_iterations > 1 else lat.f
        guess, self.change = y0, 0.0
        self.a_lag = self.accel[0]
        r_old, omega = None, 0.5
        tol = self.config.fluid.coupling_tolerance
        self.relaxation = []
        for k in range(self.config.fluid.coupling_iterations):
            if k:
                lat.f[...] = f0
                lat.steps -= 1
            self.y = guess
            self.last_outline = self.flow_step()
            self.y, self.t, self.h, self.prev_v = y0, t0, h0, v0
            self.chain_step()
            r = (self.a_iter - self.a_lag).ravel()
            self.change = float(np.max(np.abs(r)))
            self.passes, self.rel_change = k + 1, relative_change(self.a_iter, self.a_lag)
            if tol > 0.0 and self.rel_change <= tol:
                break
            if r_old is not None:  # Aitken's dynamic relaxation of the fixed point
                dr = r - r_old
                omega = -omega * float(r_old @ dr) / max(float(dr @ dr), 1e-300)
                omega = min(max(omega, AITKEN_BOUNDS[0]), AITKEN_BOUNDS[1])
            r_old = r
            self.relaxation.append(omega)
            self.a_lag = self.a_lag + omega * r.reshape(self.a_lag.shape)
            guess = self.y
        self.accel = np.array([self.a_iter, self.accel[0]])
        self.follow()


def relative_change(a_new: np.ndarray, a_old: np.ndarray) -> float:
    """The largest over the components (rows of (3, N): x, y, angular) of max |a_new - a_old| /
    max |a_new|: the change of the acceleration iterate relative to the acceleration (-; 0 where
    both vanish)."""
    num = np.abs(a_new - a_old).max(axis=-1)
    den = np.abs(a_new).max(axis=-1)
    rel = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.where(num > 0, np.inf, 0.0))
    return float(rel.max())


def clock() -> float:
    return _time.process_time()
