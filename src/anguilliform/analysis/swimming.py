"""Swimming metrics of the last full cycle (spec §9): speed, head and tail amplitudes, heading,
heading drift and turning radius. Lengths in body lengths (BL), speeds in BL/s.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import xarray as xr

from ..config import Config

__all__ = ["STILL", "last_cycle", "swimming_metrics"]

#: Displacement over the last cycle (body lengths) below which the swimmer does not translate: the
#: direction of a displacement at rounding level (a swimmer without fluid conserves its momentum
#: and moves 1e-8 BL a cycle) is noise, so the frame of the amplitudes is then the mean body axis
#: and the heading drift and turning radius are undefined (None). Swimmers move 0.1-1 BL a cycle.
STILL = 1e-6


def last_cycle(ds: xr.Dataset, config: Config) -> tuple[float, float]:
    """(t_start, t_end) of the last full cycle recorded (s)."""
    period = 1.0 / config.frequency
    t = ds["time"].values
    t1 = float(t[-1])
    t0 = t1 - period
    if t0 < float(t[0]) - 1e-9:
        raise ValueError(
            f"the run covers {t1 - t[0]:.4g} s, less than one cycle ({period:.4g} s): no cycle metrics"
        )
    return max(t0, float(t[0])), t1


def _window(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    return (t >= t0 - 1e-9) & (t <= t1 + 1e-9)


def _end_points(ds: xr.Dataset, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Head and tail end points (n_t, 2) in m: r_1 − (h/2) t_1 and r_N + (h/2) t_N."""
    phi = ds["phi"].values
    x, y = ds["x"].values, ds["y"].values
    head = np.stack(
        [x[:, 0] - 0.5 * h * np.cos(phi[:, 0]), y[:, 0] - 0.5 * h * np.sin(phi[:, 0])], -1
    )
    tail = np.stack(
        [x[:, -1] + 0.5 * h * np.cos(phi[:, -1]), y[:, -1] + 0.5 * h * np.sin(phi[:, -1])], -1
    )
    return head, tail


def swimming_metrics(ds: xr.Dataset, config: Config) -> dict[str, Any]:
    """Speed, amplitudes and heading of the last full cycle (spec §9)."""
    length = config.body.length
    period = 1.0 / config.frequency
    t = ds["time"].values
    t0, t1 = last_cycle(ds, config)
    com = np.stack([ds["com_x"].values, ds["com_y"].values], -1)
    c0 = np.array([np.interp(t0, t, com[:, 0]), np.interp(t0, t, com[:, 1])])
    disp = com[-1] - c0
    dist = float(np.hypot(*disp))
    w = _window(t, t0, t1)
    h = length / config.simulation.n_links
    head, tail = _end_points(ds, h)
    swims = dist >= STILL * length
    if swims:  # the swimming frame: the direction of the cycle's displacement
        e = disp / dist
    else:  # a swimmer that does not translate (no fluid): its mean body axis, tail to head
        axis = np.mean(head[w] - tail[w], axis=0)
        e = axis / np.hypot(*axis)
    normal = np.array([-e[1], e[0]])
    amp = [float(np.ptp((p[w] - c0) @ normal)) / 2 / length for p in (head, tail)]
    drift = None
    if swims and t0 - period >= t[0] - 1e-9:
        cm1 = np.array([np.interp(t0 - period, t, com[:, k]) for k in range(2)])
        d_prev = c0 - cm1
        drift = float(math.atan2(d_prev[0] * disp[1] - d_prev[1] * disp[0], d_prev @ disp))
    radius = None
    if drift is not None and abs(drift) > 1e-12:
        radius = dist / abs(drift) / length  # arc per cycle / angle per cycle
    # steadiness of a turn: heading drift of each of the last three cycles (needs four cycles)
    drifts = []
    if swims and t1 - 4 * period >= t[0] - 1e-9:
        ends = [np.array([np.interp(t1 - k * period, t, com[:, i]) for i in range(2)])
                for k in range(5) if t1 - k * period >= t[0] - 1e-9]  # fmt: skip
        steps = [ends[k] - ends[k + 1] for k in range(len(ends) - 1)]
        for a, b in zip(steps[1:], steps[:-1], strict=True):  # (earlier, later) cycle pairs
            drifts.append(float(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b)))
    spread = None
    if len(drifts) >= 3 and abs(np.mean(drifts)) > 1e-12:
        spread = float(np.ptp(drifts) / abs(np.mean(drifts)))
    return {
        "swim_speed": dist / period / length,
        "turning_radius": radius,
        "head_amplitude": amp[0],
        "tail_amplitude": amp[1],
        "heading_drift": drift,
        "heading_drift_spread": spread,
        "heading": float(math.atan2(e[1], e[0])),
        "cycle_start_s": t0,
        "cycle_end_s": t1,
    }
