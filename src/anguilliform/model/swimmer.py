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
from .chain import midpoint_kinematics
from .muscle import MuscleParameters, muscle_parameters
from .rhs import SwimmerParams, build_params
from .state import X1, StateLayout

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
        """The state-vector layout (:mod:`anguilliform.model.state`): the mechanics, then the blocks
        the registered terms declare."""
        return StateLayout(self.n, _rhs.state_blocks(self))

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
        """Straight, at rest, head at the origin, tail along +x; the terms' blocks at their declared
        initial values (muscles at rest, spec §5; the CPG's phases, docs/cpg.md)."""
        y = self.layout.initial()
        y[X1] = self.s_link[0]
        return y

    def atol_vector(self) -> np.ndarray:
        """Absolute tolerances: ``simulation.atol``, scaled per block (by P0 for stress)."""
        return self.layout.atol(self.config.simulation.atol)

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

        Bending modes give ``|lambda|`` ~ omega_max (undamped) or omega_max^2 delta/EI (Kelvin-Voigt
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

    # ---- derived quantities of a state --------------------------------------------------------
    def unpack(self, y: np.ndarray) -> dict[str, np.ndarray]:
        """Named views of a state (or of states stacked along the last axis): StateLayout.unpack."""
        return self.layout.unpack(y)

    def kinematics(self, y: np.ndarray) -> tuple[np.ndarray, ...]:
        """Midpoint positions and velocities of one state from (S 9): x, y, vx, vy, each (N,)."""
        st = self.unpack(y)
        return midpoint_kinematics(
            st["x1"], st["y1"], st["vx1"], st["vy1"], st["phi"], st["omega"], self.h
        )


def state_labels(swimmer: Swimmer) -> list[str]:
    """A name for every entry of the state vector (used in error messages)."""
    return swimmer.layout.labels()
