"""The contract of a force term of the compiled right-hand side (docs/architecture.md).

A term is a compiled function ``kernel(params, t, y, dy, ctx)`` with its own parameter container
``params`` (a ``typing.NamedTuple`` of scalars and arrays: numba passes it by value, each field a
typed argument), and a ``build(swimmer)`` that fills that container from a :class:`Swimmer`.
:func:`anguilliform.model.rhs.rhs_kernel` calls :func:`apply_terms` on the tuple of the registered
terms' parameters: at compile time it becomes a straight sequence of calls of the terms' kernels,
one per term, each resolved from the parameter's type and inlined. Measured
per call against the hand-fused kernel it replaced (``benchmarks/rhs_call.py``, interleaved on one
core): inlined +10-15 %, plain compiled calls +20-25 % (for 28 % less compile time),
``numba.literal_unroll`` over the same tuple about twice the time.

What a kernel may do, through :class:`Context` (shapes: N links, N-1 joints, n_act muscles; rows
named by this module's constants):

- read the kinematics of the state ``kin``: ``PHI, OM, SIN, COS`` (N), midpoint velocities
  ``VX, VY`` (N) from (S 9), joint angles ``PSI`` and their rates ``DPSI`` (N-1);
- add forces on the links (``load[FX], load[FY]``, N) and torques on the link angles
  (``load[TAU]``, N; a joint moment M_j adds +M_j to link j and -M_j to link j+1, (S 12));
- add to the preferred curvature ``load[KAPPA]`` (N-1, 1/m), which the joint term reads;
- write the muscle stimulus ``stim`` (2 n_act; left then right) for the terms after it;
- replace the links' inverse translational masses ``inertia[M11, M12, M22]`` and rotary inertias
  ``inertia[JT]`` (N; added mass of the reactive fluid, the one term that does so; the bare masses
  are ``mass``);
- write the time derivatives of its own state block into ``dy`` (offsets from ``StateLayout``).

Terms run in the order of ``rhs.REGISTRY``: sources of curvature before the joint term that turns
curvature into moments. Every term adds into the load rows (never overwrites), so terms that only
add forces may run in any order.

Besides its kernel, a :class:`Term` declares the rest of itself, so that no other module writes its
law again (each hook optional):

- ``state(swimmer)``: its blocks of the state vector (:class:`~.state.StateBlock`: name, shape,
  labels, tolerance scale, initial values); :class:`~.state.StateLayout` is built from them;
- ``curvature(swimmer, samples)``: its preferred curvature at sampled states, numpy, (n_t, N-1)
  (1/m) or None: summed over the terms into the dataset's ``preferred_curvature``;
- ``variables(swimmer, samples)``: its dataset variables (name -> (dims, values, attrs));
- ``budget(swimmer, samples)``: its entries of the momentum and energy budgets
  (``analysis.reactive.budgets``), numpy arrays by name;
- ``implicit``: its part of the implicit operator of the W-methods (an :class:`Implicit`; declared
  interface, not yet called by numerics/: docs/architecture.md).

``samples`` is a :class:`Samples`: the sampled states of a run, or of a dataset (then only the
mechanical block is known and ``Y``'s other entries are zero).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba.extending import overload

if TYPE_CHECKING:
    from .state import StateBlock
    from .swimmer import Swimmer

__all__ = ["Context", "Implicit", "Samples", "Term", "apply_terms", "f64"]


def f64(a: Any) -> np.ndarray:
    """A C-contiguous float64 copy: one array type per parameter field, so that the right-hand
    side compiles once for every configuration."""
    return np.array(a, dtype=np.float64, order="C")


# rows of Context.kin (read-only kinematics of the state; PSI and DPSI use the first N-1 entries)
PHI, OM, SIN, COS, VX, VY, PSI, DPSI = range(8)
# rows of Context.load (what the terms add up; KAPPA uses the first N-1 entries)
FX, FY, TAU, KAPPA = range(4)
# rows of Context.inertia (the links' inverse translational mass blocks and rotary inertias)
M11, M12, M22, JT = range(4)


class Context(NamedTuple):
    """Per-evaluation workspace shared by the terms (see the module docstring).

    Few arrays, in named rows: every array of a tuple passed to a kernel costs a reference-count
    pair per call, which for a per-quantity layout (19 arrays) cost 0.4 us per term and call.
    """

    n: int  # number of links N
    h: float  # link length (m)
    kin: np.ndarray  # (8, N): phi (rad), omega (rad/s), sin phi, cos phi, midpoint velocities
    #                  vx, vy (m/s, (S 9)), joint angles psi = phi_{j+1} - phi_j (rad), dpsi (rad/s)
    load: np.ndarray  # (4, N): link forces fx, fy (N), torques on the link angles tau (N m),
    #                   preferred curvature kappa (1/m, joints)
    inertia: np.ndarray  # (4, N): inverse mass blocks m11, m12, m22 (1/kg), rotary inertia (kg m^2)
    stim: np.ndarray  # (2 n_act,) muscle stimulus (0 or 1), left then right
    mass: np.ndarray  # (N,) bare link masses (kg), read-only


class Samples(NamedTuple):
    """Sampled states for the numpy evaluation of the terms (time first, like the dataset)."""

    T: np.ndarray  # (n_t,) times (s)
    Y: np.ndarray  # (n_state, n_t) states (StateLayout; zero outside the mechanics from a dataset)
    state: dict[str, np.ndarray]  # StateLayout.unpack(Y): named blocks, time last
    phi: np.ndarray  # (n_t, N) link angles (rad)
    omega: np.ndarray  # (n_t, N) angular velocities (rad/s)
    vx: np.ndarray  # (n_t, N) midpoint velocities (m/s), (S 9)
    vy: np.ndarray  # (n_t, N)
    kappa: np.ndarray | None = None  # (n_t, N-1) preferred curvature of all terms (1/m)


class Implicit(NamedTuple):
    """A term's part of the implicit operator T of the W-methods (docs/architecture.md).

    ``factor(params, y, hg, work)`` and ``solve(params, hg, work, b)`` are compiled functions: the
    first, once per step, linearises the term at ``y`` into its ``work`` array (of ``size(p)``
    entries) for a step of ``hg`` = h gamma; the second adds the term's part to the solve of
    (I - hg T) u = b. Declared, not called yet: the elastic and muscle linearisations are in their
    terms' modules (elasticity.py, muscle_drive.py), called by name by numerics/wsolve.py; what a
    generic hook needs is in docs/architecture.md ("The implicit hook").
    """

    size: Callable[[Any], int]
    factor: Any  # numba dispatcher
    solve: Any  # numba dispatcher


_KERNELS: dict[type, Any] = {}

Curvature = Callable[["Swimmer", Samples], "np.ndarray | None"]
Variables = Callable[["Swimmer", Samples], dict[str, tuple]]
Budget = Callable[["Swimmer", Samples], dict[str, np.ndarray]]


@dataclass(frozen=True)
class Term:
    """A registered force term: its name (the field of ``rhs.Terms``), its parameter type, its
    compiled kernel and the builder of its parameters from a swimmer; optionally its state blocks,
    its numpy evaluation (curvature, dataset variables, budget entries) and its implicit part (see
    the module docstring)."""

    name: str
    params: type
    kernel: Any  # numba dispatcher: kernel(params, t, y, dy, ctx) -> None
    build: Callable[[Swimmer], Any]
    state: Callable[[Swimmer], tuple[StateBlock, ...]] | None = None
    curvature: Curvature | None = None
    variables: Variables | None = None
    budget: Budget | None = None
    implicit: Implicit | None = None

    def __post_init__(self) -> None:
        _KERNELS[self.params] = self.kernel


def apply_terms(terms: Any, t: float, y: np.ndarray, dy: np.ndarray, ctx: Context) -> None:
    """Apply every term of the tuple ``terms`` in order (compiled code only)."""
    raise NotImplementedError("apply_terms is resolved by numba inside rhs_kernel")


@overload(apply_terms, inline="always")
def _apply_terms(terms, t, y, dy, ctx):
    # a straight sequence of calls, one per term, generated for the tuple's types at compile time:
    # each term's kernel (inline="always") is inlined where it is called, so its code is compiled
    # once, here (an overload per call would compile every kernel again to type it)
    scope = {}
    lines = ["def impl(terms, t, y, dy, ctx):"]
    for i, ty in enumerate(terms):
        scope[f"kernel_{i}"] = _KERNELS[ty.instance_class]  # a registered term's parameters
        lines.append(f"    kernel_{i}(terms[{i}], t, y, dy, ctx)")
    if len(lines) == 1:
        lines.append("    pass")
    exec("\n".join(lines), scope)
    return scope["impl"]
