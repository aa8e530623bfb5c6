"""Travelling square wave of muscle stimulus (spec §6).

Joint j at s_j is on on the left when frac(f t − s_j/λ_a) < d and on the right when
frac(f t − s_j/λ_a − ½) < d, and is off before its first onset. Only joints with s_j ≥ head_fraction·l
carry muscles. Switching times are known in advance, so the integrator stops and restarts at them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Config

__all__ = ["Activation"]


@dataclass(frozen=True)
class Activation:
    """Stimulus pattern of the active joints.

    Attributes
    ----------
    joints : (n_act,) int
        Indices (0-based, into the joint axis) of the joints that carry muscles.
    phase0 : (2, n_act) float
        Cycle fraction of the first onset of each muscle (left s/λ_a, right s/λ_a + ½).
    frequency : float
        f (Hz).
    duty : float
        d, fraction of the cycle a muscle is on.
    """

    joints: np.ndarray
    phase0: np.ndarray
    frequency: float
    duty: float

    @classmethod
    def from_config(cls, config: Config, s_joint: np.ndarray) -> Activation:
        a = config.activation
        length = config.body.length
        joints = np.flatnonzero(s_joint >= a.head_fraction * length * (1 - 1e-12))
        lam = a.wavelength * length
        ph = s_joint[joints] / lam
        lead, follow = ph, ph + 0.5
        rows = [lead, follow] if a.leading_side == "left" else [follow, lead]
        return cls(joints, np.vstack(rows), a.frequency, a.duty)

    def stimulus(self, t: float | np.ndarray) -> np.ndarray:
        """1.0 where a muscle is stimulated at time(s) t: shape (2, n_act) or (n_t, 2, n_act)."""
        tt = np.asarray(t, dtype=float)[..., None, None]
        cyc = self.frequency * tt - self.phase0
        on = (cyc >= 0) & (np.mod(cyc, 1.0) < self.duty)
        return on.astype(float)

    def switch_times(self, t_end: float) -> np.ndarray:
        """Sorted, unique times in (0, t_end) at which any muscle switches on or off (s)."""
        n_cyc = int(np.ceil(self.frequency * t_end)) + 1
        k = np.arange(n_cyc)[:, None, None]
        on = (k + self.phase0) / self.frequency
        off = (k + self.phase0 + self.duty) / self.frequency
        t = np.concatenate([on.ravel(), off.ravel()])
        t = np.unique(t[(t > 0) & (t < t_end)])
        if t.size:
            keep = np.concatenate([[True], np.diff(t) > 1e-12])
            t = t[keep]
        return t

    def onset_times(self, t0: float) -> np.ndarray:
        """Left-side onset time of each active joint in [t0, t0 + 1/f), for t0 >= 0: (n_act,) (s)."""
        f = self.frequency
        ph = self.phase0[0]
        k = np.ceil(f * t0 - ph - 1e-12)
        return (k + ph) / f
