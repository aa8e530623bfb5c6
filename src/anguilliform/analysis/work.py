"""Muscle power and work over the last cycle (spec §9): −f_X V_X of every muscle, in W and J."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..config import Config
from .swimming import _window, last_cycle

__all__ = ["muscle_power", "muscle_work"]


def muscle_power(ds: xr.Dataset, config: Config) -> tuple[np.ndarray, np.ndarray]:
    """Times (n_t,) of the last cycle and the power −f_X V_X (W) of every muscle, (n_t, 2, N−1).

    V_X is the lengthening rate of (S 36) at body scale (m/s), f_X the force of ``muscle_force``.
    """
    t = ds["time"].values
    t0, t1 = last_cycle(ds, config)
    w = _window(t, t0, t1)
    h = config.body.length / config.simulation.n_links
    psi = ds["joint_angle"].values[w]
    dpsi = np.diff(ds["omega"].values[w], axis=1)
    body = config.body
    bj = body.head_half_width * (1 - body.taper * ds["s_joint"].values / body.length)
    arm = bj / 2 if config.muscle.arm == "half_width" else bj
    ch, sh = np.cos(psi / 2), np.sin(psi / 2)
    vel = np.stack([(-0.5 * h * sh + arm * ch) * dpsi, (-0.5 * h * sh - arm * ch) * dpsi], 1)
    return t[w], -ds["muscle_force"].values[w] * vel


def muscle_work(ds: xr.Dataset, config: Config) -> dict[str, np.ndarray]:
    """Work (J) of each muscle over the last cycle: −∫ f_X V_X dt (spec §9), shape (2, N−1).

    Returns net, positive and negative parts (the latter ≤ 0).
    """
    tw, power = muscle_power(ds, config)
    net = np.trapezoid(power, tw, axis=0)
    pos = np.trapezoid(np.clip(power, 0, None), tw, axis=0)
    neg = np.trapezoid(np.clip(power, None, 0), tw, axis=0)
    return {"net": net, "positive": pos, "negative": neg}
