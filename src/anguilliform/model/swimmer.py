"""The discretised swimmer assembled from a configuration (spec §1–§8b).

:class:`Swimmer` holds the geometry and the packed parameters, and exposes ``rhs(t, y)`` with the
``solve_ivp`` contract. Shapes: per link ``(N,)``, per joint ``(N-1,)``, per side and active joint
``(2, n_act)`` (row 0 left, row 1 right).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property

import numpy as np
from threadpoolctl import ThreadpoolController

from ..config import Config
from ..units import STRESS_UNIT, WIDTH_UNIT
from . import rhs as _rhs
from .activation import Activation
from .muscle import MuscleParameters, muscle_parameters
from .rhs import SwimmerParams, build_params
from .state import StateLayout

__all__ = ["Swimmer", "state_labels"]


@cache
def _blas_controller() -> ThreadpoolController:
    """threadpoolctl's handle on the loaded BLAS libraries, searched for once (≈ 3 ms a search,
    as much as the whole eigenvalue problem at N = 21); numpy's, the one eigvals calls, is loaded
    with numpy."""
    return ThreadpoolController()


@dataclass(frozen=True, eq=False)
class Swimmer:
    """The swimmer of a configuration; build with ``Swimmer.from_config(config)``."""

    config: Config
    n: int  # number of links N
    h: float  # link length (m)
    s_link: np.ndarray  # (N,) arc length of link midpoints (m)
    s_joint: np.ndarray  # (N-1,) arc length of joints (m)
    b_link: np.ndarray  # (N,) half-width at link midpoints (m)
    b_joint: np.ndarray  # (N-1,) half-width at joints (m)
    mass: np.ndarray  # (N,) link masses (kg)
    inertia: np.ndarray  # (N,) link moments of inertia about their midpoints (kg m^2)
    EI: np.ndarray  # (N-1,) bending stiffness at joints (N m^2)
    delta: np.ndarray  # (N-1,) damping coefficient at joints (N m^2 s)
    delta_link: np.ndarray  # (N,) damping coefficients per link, for damping_target="absolute"
    active: np.ndarray  # (n_act,) int indices of joints that carry muscles
    gain: np.ndarray  # (2, n_act) (S 37) gain kappa/P (1/(m Pa)), rows left, right
    arm: np.ndarray  # (n_act,) muscle arm w (m)
    muscle: MuscleParameters
    activation: Activation

    @classmethod
    def from_config(cls, config: Config) -> Swimmer:
        b, sim, mc = config.body, config.simulation, config.muscle
        n = sim.n_links
        h = b.length / n
        s_link = (np.arange(n) + 0.5) * h
        s_joint = np.arange(1, n) * h
        b0 = b.head_half_width
        b_link = b0 * (1.0 - b.taper * s_link / b.length)
        b_joint = b0 * (1.0 - b.taper * s_joint / b.length)
        a = b.semi_height
        area = np.pi * a * b_link  # (S 2-4)
        second = np.pi * a * b_link**3 / 4.0
        mass = b.density * area * h
        if b.link_inertia == "rigid_link":
            inertia = b.density * h * (second + area * h**2 / 12.0)  # spec §2
        else:
            inertia = b.density * h * (second + a * b_link * h**2 / 12.0)  # as printed (§10)
        if config.stiffness_scaling == "ab3":
            EI = b.young_modulus * np.pi * a * b_joint**3 / 4.0
        else:
            EI = b.young_modulus * np.pi * a * b0 * b_joint**2 / 4.0
        if b.damping_scaling == "ab3":
            delta = 0.5 * a * b_joint**3 * b.damping  # (S 21)
            delta_link = 0.5 * a * b_link**3 * b.damping
        else:
            delta = 0.5 * a * b0 * b_joint**2 * b.damping
            delta_link = 0.5 * a * b0 * b_link**2 * b.damping
        act = Activation.from_config(config, s_joint)
        active = act.joints
        bj = b_joint[active]
        arm = bj / 2.0 if mc.arm == "half_width" else bj.copy()
        area_factor = bj / b0 if mc.stress_scaling == "area" else np.ones_like(bj)
        base_gain = (
            mc.curvature_gain
            * mc.force_density
            * (bj / WIDTH_UNIT) ** 2
            * area_factor
            / STRESS_UNIT
        )
        gain = np.vstack([mc.left_force_factor * base_gain, mc.right_force_factor * base_gain])
        mpar = muscle_parameters(
            mc.parameter_set,
            length_dependence=mc.length_dependence,
            constant_lambda=mc.constant_lambda,
            velocity_dependence=mc.velocity_dependence,
            constant_alpha=mc.constant_alpha,
            alpha_labels=mc.alpha_labels,
        )
        return cls(
            config=config, n=n, h=h, s_link=s_link, s_joint=s_joint, b_link=b_link,
            b_joint=b_joint, mass=mass, inertia=inertia, EI=EI, delta=delta,
            delta_link=delta_link, active=active, gain=gain, arm=arm, muscle=mpar,
            activation=act,
        )  # fmt: skip

    # ---- state layout -------------------------------------------------------------------------
    @property
    def muscle_driven(self) -> bool:
        return self.config.muscle_driven

    @property
    def cpg(self) -> bool:
        return self.config.drive.kind == "cpg"

    @property
    def n_act(self) -> int:
        return int(self.active.shape[0]) if self.muscle_driven else 0

    @cached_property
    def layout(self) -> StateLayout:
        """The state-vector layout (:mod:`anguilliform.model.state`)."""
        return StateLayout(self.n, self.n_act, self.cpg)

    @property
    def n_state(self) -> int:
        return self.layout.size

    @property
    def phase_bias(self) -> float:
        """CPG phase lag per active joint (rad): cpg.phase_bias or 2 pi h / lambda_a."""
        pb = self.config.cpg.phase_bias
        lam = self.config.activation.wavelength * self.config.body.length
        return 2 * np.pi * self.h / lam if pb is None else pb

    def initial_state(self) -> np.ndarray:
        """Straight, at rest, head at the origin, tail along +x, muscles at rest (spec §5).

        CPG phases: the locked travelling wave theta_k = -2 pi s_k / lambda_a (so that the first
        onsets are those of the square-wave drive), or uniform random phases in that cycle.
        """
        y = np.zeros(self.n_state)
        y[0] = self.s_link[0]
        if self.cpg and self.n_act:
            lam = self.config.activation.wavelength * self.config.body.length
            th = -2 * np.pi * self.s_joint[self.active] / lam
            if self.config.cpg.initial_phase == "random":
                th = -2 * np.pi * np.random.default_rng(self.config.cpg.seed).random(self.n_act)
            y[self.layout.block("cpg_phase")] = th
        return y

    def atol_vector(self) -> np.ndarray:
        """Absolute tolerances: ``simulation.atol`` for mechanics and calcium, scaled by P0 for stress."""
        return self.layout.atol(self.config.simulation.atol, self.muscle.P0)

    # ---- fluid -------------------------------------------------------------------------------
    @property
    def resistive(self) -> bool:
        """Taylor's resistive forces on (spec §8b): fluid.model 'resistive' or 'combined'."""
        f = self.config.fluid
        return bool(f.enabled) and f.model in ("resistive", "combined")

    @property
    def reactive(self) -> bool:
        """Lighthill's reactive forces on (docs/model.md (R 1-7)): 'reactive' or 'combined'."""
        f = self.config.fluid
        return bool(f.enabled) and f.model in ("reactive", "combined")

    @cached_property
    def added_mass(self) -> np.ndarray:
        """(N,) lateral added mass per unit length m_a = C_a rho_f pi a^2 (kg/m), (R 1).

        The section is an ellipse of semi-axes a (vertical) and b (lateral, in the swimming plane);
        moving along b it carries rho_f pi a^2 per unit length (the semi-axis across the motion).
        Zero when the reactive forces are off.
        """
        f, a = self.config.fluid, self.config.body.semi_height
        value = f.added_mass_coefficient * f.density * np.pi * a**2 if self.reactive else 0.0
        return np.full(self.n, value)

    def water_momentum(self, y: np.ndarray) -> np.ndarray:
        """Slice momentum of the water, sum_i m_a h w_i n_i (kg m/s), (R 2); y one state or (n_state, n_t)."""
        vx, vy = self._midpoint_velocities(y)
        phi = self.unpack(y)["phi"]
        s, c = np.sin(phi), np.cos(phi)
        mu = (self.added_mass * self.h)[:, None] if np.ndim(y) > 1 else self.added_mass * self.h
        w = -s * vx + c * vy
        return np.array([np.sum(-mu * w * s, axis=0), np.sum(mu * w * c, axis=0)])

    def water_energy(self, y: np.ndarray) -> np.ndarray:
        """Kinetic energy of the water slices (J), sum_i (m_a h w_i^2 + m_a h^3 omega_i^2 / 12) / 2."""
        vx, vy = self._midpoint_velocities(y)
        st = self.unpack(y)
        s, c, om = np.sin(st["phi"]), np.cos(st["phi"]), st["omega"]
        mu = (self.added_mass * self.h)[:, None] if np.ndim(y) > 1 else self.added_mass * self.h
        w = -s * vx + c * vy
        return 0.5 * np.sum(mu * (w**2 + self.h**2 * om**2 / 12.0), axis=0)

    def tail_shedding(self, y: np.ndarray) -> dict[str, np.ndarray]:
        """Lighthill's tail term (R 7): force F_tail (N), and its power F_tail . v_tail (W) = m_a u w^2 / 2.

        With u = v.t < 0 when the tail moves head first, -power = m_a w^2 (-u) / 2 is the kinetic
        energy shed into the wake per unit time.
        """
        vx, vy = self._midpoint_velocities(y)
        st = self.unpack(y)
        phi, om = st["phi"][-1], st["omega"][-1]
        s, c = np.sin(phi), np.cos(phi)
        u = c * vx[-1] + s * vy[-1]
        w = -s * vx[-1] + c * vy[-1] + 0.5 * self.h * om
        ma = self.added_mass[-1]
        fn, ft = ma * u * w, -0.5 * ma * w * w
        return {
            "fx": -fn * s + ft * c, "fy": fn * c + ft * s, "u": u, "w": w,
            "power": 0.5 * ma * u * w * w,
        }  # fmt: skip

    def _midpoint_velocities(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Midpoint velocities vx, vy, (N,) or (N, n_t), of one state or of states (n_state, n_t)."""
        if np.ndim(y) == 1:
            _x, _y, vx1, vy1 = self.kinematics(y)
            return vx1, vy1
        st = self.unpack(y)
        phi, om = st["phi"], st["omega"]
        c, s = np.cos(phi), np.sin(phi)
        hh = 0.5 * self.h
        zero = np.zeros((1, phi.shape[1]))
        vx = st["vx1"] - np.concatenate(
            [zero, np.cumsum(hh * (s[:-1] * om[:-1] + s[1:] * om[1:]), 0)]
        )
        vy = st["vy1"] + np.concatenate(
            [zero, np.cumsum(hh * (c[:-1] * om[:-1] + c[1:] * om[1:]), 0)]
        )
        return vx, vy

    # ---- right-hand side ----------------------------------------------------------------------
    def kernel_args(self, stim: np.ndarray) -> SwimmerParams:
        """Parameters of ``rhs.rhs_kernel(t, y, p)`` with the stimulus fixed to ``stim`` (2 n_act,)."""
        return build_params(self, stim)

    def rhs_segment(self, stim: np.ndarray):
        """``fun(t, y)`` with the muscle stimulus fixed to ``stim`` (2 n_act,), for one segment."""
        p = self.kernel_args(stim)
        kern = _rhs.rhs_kernel

        def fun(t: float, y: np.ndarray) -> np.ndarray:
            return kern(t, y, p)

        return fun

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt (the ``solve_ivp`` contract); the stimulus is evaluated at ``t`` (spec §6)."""
        stim = self.activation.stimulus(t).ravel() if self.n_act else np.zeros(0)
        return self.rhs_segment(stim)(t, y)

    def spectrum(self) -> np.ndarray:
        """Eigenvalues (1/s) of the mechanical Jacobian at the straight rest state, fluid off.

        Bending modes give |lambda| ~ omega_max (undamped) or omega_max^2 delta/EI (Kelvin-Voigt
        damping, overdamped above omega = 2 EI/delta, i.e. on the negative real axis).
        """
        # forward differences through the rhs closure (not the compiled fd_jacobian, so that
        # choosing a method does not cost a JIT compilation)
        f = self.rhs_segment(np.zeros(2 * self.n_act))
        y = self.initial_state()
        n = 2 * self.n + 4
        f0 = f(0.0, y)[:n]
        jac = np.empty((n, n))
        for k in range(n):
            e = y.copy()
            e[k] += 1e-7
            jac[:, k] = (f(0.0, e)[:n] - f0) / 1e-7
        # one BLAS thread: LAPACK's dgeev on a (2N+4)^2 matrix gains nothing from a second thread,
        # and when the other core is busy its spin-waiting threads made one call 15-50x slower
        # (0.45-1.6 s instead of 0.03 s at N = 100; docs/performance.md)
        with _blas_controller().limit(limits=1, user_api="blas"):
            return np.linalg.eigvals(jac)

    def stiffness_estimate(self) -> float:
        """Spectral radius (1/s) of :meth:`spectrum`."""
        return float(np.abs(self.spectrum()).max())

    def solver_method(self) -> str:
        """The integrator to use: ``simulation.method``, with 'auto' resolved.

        'auto' (by measurement, docs/solvers.md and docs/performance.md): the compiled explicit
        'dopri5', unless the problem is stiff with its stiff eigenvalues on the negative real axis
        (largest imaginary part below 5 % of the radius: damped bending modes). Then, above a
        spectral radius of 3000/s (N > 35), the IMEX pair 'ark4' for the prescribed and the
        square-wave muscle drives (stiff part implicit, O(N) per step, order 4: fewer steps than
        'rosw' and 'rkc' at every N measured); for the CPG drive 'rkc' above 10000/s and 'rosw'
        above 2e5/s (its switches, inside steps, cost the IMEX pair accuracy). Undamped bodies
        (imaginary stiff eigenvalues) stay with dopri5.
        """
        method = self.config.simulation.method
        if method != "auto":
            return method
        ev = self.spectrum()
        rho = float(np.abs(ev).max())
        if float(np.abs(ev.imag).max()) >= 0.05 * rho:
            return "dopri5"
        if self.config.drive.kind != "cpg":
            return "ark4" if rho > 3000.0 else "dopri5"
        if rho > 2.0e5:
            return "rosw"
        if rho > 10000.0:
            return "rkc"
        return "dopri5"

    # ---- derived quantities of a state --------------------------------------------------------
    def unpack(self, y: np.ndarray) -> dict[str, np.ndarray]:
        """Named views of a state (or of states stacked along the last axis): StateLayout.unpack."""
        return self.layout.unpack(y)

    def kinematics(self, y: np.ndarray) -> tuple[np.ndarray, ...]:
        """Midpoint positions and velocities of one state from (S 9): x, y, vx, vy, each (N,)."""
        st = self.unpack(y)
        phi, om = st["phi"], st["omega"]
        c, s = np.cos(phi), np.sin(phi)
        hh = 0.5 * self.h
        x = st["x1"] + np.concatenate([[0.0], np.cumsum(hh * (c[:-1] + c[1:]))])
        yy = st["y1"] + np.concatenate([[0.0], np.cumsum(hh * (s[:-1] + s[1:]))])
        vx = st["vx1"] - np.concatenate(
            [[0.0], np.cumsum(hh * (s[:-1] * om[:-1] + s[1:] * om[1:]))]
        )
        vy = st["vy1"] + np.concatenate(
            [[0.0], np.cumsum(hh * (c[:-1] * om[:-1] + c[1:] * om[1:]))]
        )
        return x, yy, vx, vy

    def preferred_curvature(self, t: float, y: np.ndarray) -> np.ndarray:
        """kappa_j (1/m) at every joint, (N-1,), for state y at time t."""
        return self.preferred_curvature_series(np.array([float(t)]), y[:, None])[0]

    def preferred_curvature_series(self, T: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """kappa (n_t, N-1) in 1/m for states Y (n_state, n_t) at times T (n_t,)."""
        d = self.config.drive
        if d.kind == "prescribed":
            k, om = 2 * np.pi / (d.wavelength * self.config.body.length), 2 * np.pi * d.frequency
            r = np.ones_like(T)
            if d.ramp_time > 0:
                r = np.where(T < d.ramp_time, 0.5 * (1 - np.cos(np.pi * T / d.ramp_time)), 1.0)
            return d.offset + r[:, None] * d.amplitude * np.sin(
                k * self.s_joint[None, :] - om * T[:, None]
            )
        kappa = np.zeros((T.size, self.n - 1))
        cp = self.config.cpg
        if self.cpg and cp.forcing_amplitude != 0.0:
            lam = self.config.activation.wavelength * self.config.body.length
            sel = self.s_joint >= cp.forcing_region * self.config.body.length
            arg = (
                2 * np.pi * cp.forcing_frequency * T[:, None]
                - 2 * np.pi * self.s_joint[None, sel] / lam
            )
            kappa[:, sel] += cp.forcing_amplitude * np.sin(arg)
        if self.n_act:
            p = self.unpack(Y)["stress"]  # (2, n_act, n_t)
            kappa[:, self.active] = (self.gain[1][:, None] * p[1] - self.gain[0][:, None] * p[0]).T
        return kappa


def state_labels(swimmer: Swimmer) -> list[str]:
    """A name for every entry of the state vector (used in error messages)."""
    return swimmer.layout.labels(swimmer.active)
