"""The central pattern generator drive (docs/cpg.md): a chain of phase oscillators, one per active
joint, with strain feedback through a first-order sensory filter, and the optional sinusoidal
bending of the tail of the entrainment experiment. Its state block is (theta, sigma), (n_act,) each.

theta_k' = 2 pi f + a_d sin(theta_{k-1} - theta_k - phi) + a_a sin(theta_{k+1} - theta_k + phi)
           - g sigma_k sin(theta_k),
with sigma_k the left-side strain (S 36) at joint k, low-pass filtered with time constant tau
(tau = 0: instantaneous). Left on while theta_k >= 0 and frac(theta_k / 2 pi) < duty; right half a
cycle later (spec §6 with theta for 2 pi (f t - s/lambda)). The stimulus is written into the
context for the muscle term, which runs next.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from .state import StateBlock
from .term import KAPPA, PSI, Samples, Term, f64

if TYPE_CHECKING:
    from .swimmer import Swimmer

__all__ = ["CPG", "CpgParams", "cpg_stimulus", "stimulus_series"]


class CpgParams(NamedTuple):
    """Oscillator chain and tail forcing (docs/cpg.md)."""

    on: bool  # drive.kind == "cpg" with muscles
    off: int  # offset of the phases theta in the state vector (StateLayout "cpg_phase")
    act: np.ndarray  # (n_act,) int64 joint index of each oscillator
    w: np.ndarray  # (n_act,) muscle arm (m), for the strain (S 36)
    omega: float  # 2 pi f (rad/s)
    a_desc: float  # descending coupling a_d (rad/s)
    a_asc: float  # ascending coupling a_a (rad/s)
    bias: float  # phase lag per oscillator phi (rad)
    gain: float  # strain feedback gain g (rad/s)
    tau: float  # sensory filter time constant (s); 0: unfiltered
    duty: float  # fraction of a cycle each side is on (-)
    f_amp: float  # tail forcing amplitude (1/m)
    f_omega: float  # tail forcing angular frequency (rad/s)
    f_region: float  # arc length from which the tail is forced (m)
    f_k: float  # tail forcing wavenumber (1/m)
    s_joint: np.ndarray  # (N-1,) arc length of the joints (m)


def build(sw: Swimmer) -> CpgParams:
    c = sw.config
    cp, a = c.cpg, c.activation
    on = bool(sw.cpg and sw.n_act)
    return CpgParams(
        on,
        sw.layout.block("cpg_phase").start if on else 0,
        np.array(sw.active if sw.n_act else [], dtype=np.int64),
        f64(sw.arm if sw.n_act else []),
        float(2 * np.pi * a.frequency),
        float(cp.coupling_descending),
        float(cp.coupling_ascending),
        float(sw.phase_bias),
        float(cp.feedback_gain),
        float(cp.feedback_delay),
        float(a.duty),
        float(cp.forcing_amplitude),
        float(2 * np.pi * cp.forcing_frequency),
        float(cp.forcing_region * c.body.length),
        float(2 * np.pi / (a.wavelength * c.body.length)),
        f64(sw.s_joint),
    )


@njit(cache=True, error_model="numpy")
def cpg_stimulus(theta, duty, stim):
    """On/off stimulus (2 n_act,) of the oscillator phases theta (n_act,) into stim."""
    nact = theta.shape[0]
    for k in range(nact):
        cyc = theta[k] / (2.0 * np.pi)
        stim[k] = 1.0 if (cyc >= 0.0 and cyc - np.floor(cyc) < duty) else 0.0
        cr = cyc - 0.5
        stim[nact + k] = 1.0 if (cr >= 0.0 and cr - np.floor(cr) < duty) else 0.0


@njit(cache=True, error_model="numpy", inline="always")
def cpg_term(p, t, y, dy, ctx):
    """d(theta)/dt and d(sigma)/dt into dy; the stimulus into ctx.stim; the tail forcing into KAPPA."""
    if not p.on:
        return
    # fields bound to locals once: an array read from a tuple inside a loop costs a refcount pair
    act, w, psi, kappa, s_joint = p.act, p.w, ctx.kin[PSI], ctx.load[KAPPA], p.s_joint
    off, h, tau = p.off, ctx.h, p.tau
    nact = act.shape[0]
    for k in range(nact):
        th = y[off + k]
        sig = y[off + nact + k]
        j = act[k]
        strain = (h * np.cos(0.5 * psi[j]) + 2.0 * w[k] * np.sin(0.5 * psi[j])) / h - 1.0
        if tau > 0.0:
            dy[off + nact + k] = (strain - sig) / tau
        else:
            dy[off + nact + k] = 0.0
            sig = strain
        rate = p.omega - p.gain * sig * np.sin(th)
        if k > 0:
            rate += p.a_desc * np.sin(y[off + k - 1] - th - p.bias)
        if k < nact - 1:
            rate += p.a_asc * np.sin(y[off + k + 1] - th + p.bias)
        dy[off + k] = rate
    cpg_stimulus(y[off : off + nact], p.duty, ctx.stim)
    if p.f_amp != 0.0:  # tail bent sinusoidally (entrainment experiment)
        for j in range(s_joint.shape[0]):
            if s_joint[j] >= p.f_region:
                kappa[j] += p.f_amp * np.sin(p.f_omega * t - p.f_k * s_joint[j])


def state(sw: Swimmer) -> tuple[StateBlock, ...]:
    """The phases theta and filtered strains sigma, (n_act,) each, with the CPG drive.

    Initial phases: the locked travelling wave theta_k = -2 pi s_k / lambda_a (so that the first
    onsets are those of the square-wave drive), or uniform random phases in that cycle. Their
    tolerance is scaled by P0 like the stresses before them, so that restarts and step sequences
    stay those of the stored results (docs/solvers.md).
    """
    if not sw.cpg:
        return ()
    m = sw.n_act
    joints = [int(j) + 1 for j in sw.active[:m]]
    th = None
    if m:
        lam = sw.config.activation.wavelength * sw.config.body.length
        th = -2 * np.pi * sw.s_joint[sw.active] / lam
        if sw.config.cpg.initial_phase == "random":
            th = -2 * np.pi * np.random.default_rng(sw.config.cpg.seed).random(m)
    p0 = sw.muscle.P0
    return (
        StateBlock("cpg_phase", (m,), tuple(f"cpg_phase[joint {j}]" for j in joints), p0, th),
        StateBlock("cpg_strain", (m,), tuple(f"cpg_strain[joint {j}]" for j in joints), p0),
    )


def stimulus_series(sw: Swimmer, theta: np.ndarray) -> np.ndarray:
    """The stimulus (n_t, 2, n_act) of sampled phases theta (n_act, n_t): :func:`cpg_stimulus`."""
    cyc = theta.T / (2 * np.pi)  # (n_t, n_act)
    d = sw.config.activation.duty
    out = np.zeros((cyc.shape[0], 2, cyc.shape[1]))
    for side, shift in ((0, 0.0), (1, 0.5)):
        c = cyc - shift
        out[:, side] = ((c >= 0) & (c - np.floor(c) < d)).astype(float)
    return out


def curvature(sw: Swimmer, samples: Samples) -> np.ndarray | None:
    """The tail forcing's curvature (n_t, N-1) (1/m) at the sampled times, None without it."""
    cp = sw.config.cpg
    if not sw.cpg or cp.forcing_amplitude == 0.0:
        return None
    T = samples.T
    lam = sw.config.activation.wavelength * sw.config.body.length
    sel = sw.s_joint >= cp.forcing_region * sw.config.body.length
    arg = 2 * np.pi * cp.forcing_frequency * T[:, None] - 2 * np.pi * sw.s_joint[None, sel] / lam
    kappa = np.zeros((T.size, sw.n - 1))
    kappa[:, sel] += cp.forcing_amplitude * np.sin(arg)
    return kappa


def variables(sw: Swimmer, samples: Samples) -> dict[str, tuple]:
    """The oscillators' phase (rad) and filtered strain fed back to them (time, joint)."""
    if not sw.cpg:
        return {}
    nt, nj = samples.T.size, sw.n - 1
    ph = np.zeros((nt, nj))
    ph[:, sw.active] = samples.state["cpg_phase"].T
    sigma = np.zeros((nt, nj))
    sigma[:, sw.active] = samples.state["cpg_strain"].T
    dims = ("time", "joint")
    strain = "filtered left-side strain fed back to the CPG"
    return {
        "cpg_phase": (
            dims,
            ph,
            {"units": "rad", "long_name": "oscillator phase (0 without muscle)"},
        ),
        "cpg_strain": (dims, sigma, {"units": "1", "long_name": strain}),
    }


CPG = Term("cpg", CpgParams, cpg_term, build, state=state, curvature=curvature, variables=variables)
