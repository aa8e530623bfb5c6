"""The compiled right-hand side of the swimmer, assembled from its force terms (spec §3-§8b).

State layout: :mod:`anguilliform.model.state`. ``rhs_kernel(t, y, p)`` computes the kinematics of
the state, lets every registered term add its forces, torques, curvature and state rates
(:mod:`anguilliform.model.term`, in the order of :data:`REGISTRY`), and solves the chain's
Newton–Euler equations for the accelerations in O(N) (:func:`.chain.chain_accelerations`).

Adding a force term: a module with its parameter NamedTuple, its kernel and its builder, one
``Term`` in :data:`REGISTRY`, and its configuration section (docs/architecture.md).
"""

from __future__ import annotations

from collections import namedtuple
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba import njit

from . import chain
from .chain import ChainParams, chain_accelerations, midpoint_kinematics, midpoint_velocities
from .cpg import CPG
from .elasticity import ELASTICITY
from .fluid import REACTIVE, TAYLOR
from .hydro import HYDRO
from .muscle_drive import MUSCLES
from .prescribed import PRESCRIBED
from .state import X1, Y1, StateBlock, mechanics_offsets
from .term import (
    COS,
    DPSI,
    FX,
    FY,
    JT,
    M11,
    M12,
    M22,
    OM,
    PHI,
    PSI,
    SIN,
    TAU,
    VX,
    VY,
    Context,
    Samples,
    Term,
    apply_terms,
)

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = ["REGISTRY", "SwimmerParams", "Terms", "build_params", "preferred_curvature", "rhs_kernel",
           "sample_states", "state_blocks", "term_budgets", "term_variables"]  # fmt: skip

#: The force terms, in the order they run: link forces, then the sources of preferred curvature
#: (the CPG before the muscles it stimulates), then the joints that turn curvature into moments,
#: then the reactive fluid, whose added mass changes the links' inertia, and the Navier-Stokes
#: water's frozen loads (with the coupling's added mass; off unless fluid.model = navier_stokes).
REGISTRY: tuple[Term, ...] = (TAYLOR, PRESCRIBED, CPG, MUSCLES, ELASTICITY, REACTIVE, HYDRO)

#: The order of the terms' state blocks after the mechanics: the registry's, except that the
#: muscles' blocks precede the CPG's (the layout of saved states, restarted from result files).
STATE_ORDER: tuple[Term, ...] = (TAYLOR, PRESCRIBED, MUSCLES, CPG, ELASTICITY, REACTIVE)

#: The parameters of every registered term, by name (``p.terms.elasticity``, ...).
Terms = namedtuple("Terms", [term.name for term in REGISTRY], module=__name__)  # type: ignore[misc]


class SwimmerParams(NamedTuple):
    """Everything ``rhs_kernel`` needs besides (t, y)."""

    chain: ChainParams
    stim: np.ndarray  # (2 n_act,) muscle stimulus of the segment (0 or 1), left then right
    terms: Any  # Terms: one parameter NamedTuple per registered term


def build_params(sw: Swimmer, stim: np.ndarray) -> SwimmerParams:
    """The kernel's parameters for a swimmer, with the segment's stimulus ``stim`` (2 n_act,)."""
    stim = np.array(stim, dtype=np.float64, order="C")
    if stim.shape != (2 * sw.n_act,):  # the CPG term writes 2 n_act entries into its copy
        raise ValueError(f"stim has shape {stim.shape}: expected ({2 * sw.n_act},) (2 n_act)")
    terms = Terms(*(term.build(sw) for term in REGISTRY))
    return SwimmerParams(chain.build(sw), stim, terms)


def state_blocks(sw: Swimmer) -> tuple[StateBlock, ...]:
    """The state blocks the registered terms declare (after the mechanics), in the order of
    :data:`STATE_ORDER`, then of any other registered term."""
    order = [t for t in STATE_ORDER if t in REGISTRY] + [
        t for t in REGISTRY if t not in STATE_ORDER
    ]
    return tuple(b for term in order if term.state is not None for b in term.state(sw))


def sample_states(
    sw: Swimmer, T: np.ndarray, Y: np.ndarray, vx: np.ndarray | None = None,
    vy: np.ndarray | None = None,
) -> Samples:  # fmt: skip
    """:class:`Samples` of states Y (n_state, n_t) at times T (n_t,), with their preferred
    curvature; the midpoint velocities (n_t, N) are computed from (S 9) unless given."""
    st = sw.layout.unpack(Y)
    if vx is None or vy is None:
        kin = midpoint_kinematics(st["x1"], st["y1"], st["vx1"], st["vy1"], st["phi"],
                                  st["omega"], sw.h)  # fmt: skip
        vx, vy = np.ascontiguousarray(kin[2].T), np.ascontiguousarray(kin[3].T)
    samples = Samples(T, Y, st, st["phi"].T, st["omega"].T, vx, vy)
    return samples._replace(kappa=preferred_curvature(sw, samples))


def preferred_curvature(sw: Swimmer, samples: Samples) -> np.ndarray:
    """kappa (n_t, N-1) in 1/m: the sum of the terms' curvature at the samples (spec §8, (S 37))."""
    kappa = np.zeros((samples.T.size, sw.n - 1))
    for term in REGISTRY:
        part = None if term.curvature is None else term.curvature(sw, samples)
        if part is not None:
            kappa += part
    return kappa


def term_variables(sw: Swimmer, samples: Samples) -> dict[str, tuple]:
    """The dataset variables of every term (name -> (dims, values, attrs)), in registry order."""
    out: dict[str, tuple] = {}
    for term in REGISTRY:
        if term.variables is not None:
            out.update(term.variables(sw, samples))
    return out


def term_budgets(sw: Swimmer, samples: Samples) -> dict[str, np.ndarray]:
    """The budget entries of every term (name -> array), in registry order."""
    out: dict[str, np.ndarray] = {}
    for term in REGISTRY:
        if term.budget is not None:
            out.update(term.budget(sw, samples))
    return out


@njit(cache=True, error_model="numpy")
def rhs_kernel(t, y, p):
    """dy/dt (same shape as y) for the whole swimmer at time t (s), parameters p (SwimmerParams)."""
    ch = p.chain
    n, h = ch.n, ch.h
    dy = np.empty_like(y)
    iphi, ivx1, ivy1, iom, iend = mechanics_offsets(n)
    phi = y[iphi : iphi + n]
    om = y[iom:iend]
    # explicit loops, not array expressions: each of those allocated a temporary (1 us per call at
    # N = 21 in all, benchmarks/rhs_call.py)
    kin = np.empty((8, n))
    inertia = np.empty((4, n))
    m, J = ch.m, ch.J
    for i in range(n):
        kin[PHI, i] = phi[i]
        kin[OM, i] = om[i]
        kin[SIN, i] = np.sin(phi[i])
        kin[COS, i] = np.cos(phi[i])
        inertia[M11, i] = 1.0 / m[i]
        inertia[M12, i] = 0.0
        inertia[M22, i] = inertia[M11, i]
        inertia[JT, i] = J[i]
    for i in range(n - 1):
        kin[PSI, i] = phi[i + 1] - phi[i]
        kin[DPSI, i] = om[i + 1] - om[i]
    kin[PSI, n - 1] = 0.0
    kin[DPSI, n - 1] = 0.0
    midpoint_velocities(y[ivx1], y[ivy1], kin[SIN], kin[COS], om, h, kin[VX], kin[VY])
    load = np.zeros((4, n))
    ctx = Context(n, h, kin, load, inertia, p.stim.copy(), ch.m)
    apply_terms(p.terms, t, y, dy, ctx)  # one inlined call per registered term, in order
    # O(N) Newton-Euler solve (S 10-14) for the accelerations; writes dy[ivx1 : iend]
    chain_accelerations(n, h, ch.m, inertia[M11], inertia[M12], inertia[M22], inertia[JT],
                        kin[SIN], kin[COS], om, load[FX], load[FY], load[TAU], dy)  # fmt: skip
    dy[X1] = y[ivx1]
    dy[Y1] = y[ivy1]
    for i in range(n):
        dy[iphi + i] = om[i]
    return dy
