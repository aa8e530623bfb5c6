"""Swimming metrics of the last full cycle (spec §9): speed, head and tail amplitudes, heading,
heading drift and turning radius, and whether the swimming is steady. Lengths in body lengths (BL),
speeds in BL/s.

Steady swimming (docs/metrics.md): the cycle-mean speed changed by at most
``simulation.steady_tolerance`` (relative) between the last two complete cycles, with at least three
complete cycles recorded — the criterion of the steady stop (``driver.runstate.RunState.cycle_end``), measured on
the saved dataset under either stop rule. A steady turn (the only path with a turning radius):
steady swimming whose heading changes by at least :data:`MIN_TURN_DRIFT` per cycle, by the same
amount (spread at most :data:`MAX_TURN_SPREAD` of the mean) in each of the last three cycles.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import xarray as xr

from ..config import Config

__all__ = [
    "MAX_TURN_SPREAD",
    "MIN_TURN_DRIFT",
    "STILL",
    "last_cycle",
    "speed_drift",
    "swimming_metrics",
]

#: A steady turn changes heading by at least this much per cycle (rad): 1°.
MIN_TURN_DRIFT = math.radians(1.0)
#: ... by the same amount in each of the last three cycles: (max − min) / |mean| at most this.
MAX_TURN_SPREAD = 0.1
#: Displacement over a cycle (body lengths) below which the swimmer does not translate (swimmers
#: move 0.1-1 BL a cycle; without fluid the centre of mass keeps its momentum and moves 1e-8 BL a
#: cycle, by rounding). The direction of such a displacement is noise, so the frame of the
#: amplitudes is then the mean body axis, the heading drift and turning radius are undefined
#: (None), and the speed drift is measured against this floor instead of the speed.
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


def speed_drift(ds: xr.Dataset, config: Config) -> tuple[float | None, int]:
    """Relative change of the cycle-mean swimming speed between the last two complete cycles,
    |v_k − v_{k−1}| / max(|v_k|, v_floor), and the number of complete cycles recorded.

    Cycles end at the last sample, as :func:`last_cycle`'s (under stop='steady' those are the
    cycle boundaries the steady stop compares); v_k = |COM(t_k) − COM(t_k − T)| / T;
    v_floor = :data:`STILL` body lengths per cycle. None with fewer than two cycles.
    """
    period = 1.0 / config.frequency
    t = ds["time"].values
    n_cycles = int(math.floor((t[-1] - t[0]) / period + 1e-9))
    if n_cycles < 2:
        return None, n_cycles
    ends = [t[-1] - k * period for k in range(3)]
    com = [np.array([np.interp(e, t, ds[c].values) for c in ("com_x", "com_y")]) for e in ends]
    v_k, v_prev = (float(np.hypot(*(com[k] - com[k + 1]))) / period for k in range(2))
    floor = STILL * config.body.length / period
    return abs(v_k - v_prev) / max(v_k, floor), n_cycles


def _steady_turn(
    steady: bool, drift: float | None, spread: float | None
) -> tuple[bool, str | None]:
    """Whether the path is a steady turn (module doc), and if not why (a note)."""
    if not steady:
        return False, "the swimming is not steady (see steady and speed_drift_per_cycle)"
    if drift is None or abs(drift) < MIN_TURN_DRIFT:
        return False, (
            f"not a turn: heading drift below {math.degrees(MIN_TURN_DRIFT):g}° per cycle "
            "(a straight path; its radius is ill-conditioned)"
        )
    if spread is None or spread > MAX_TURN_SPREAD:
        return False, (
            "not a steady turn: the heading drift of the last three cycles "
            + (
                "is undefined (fewer than four cycles)"
                if spread is None
                else f"spreads by {100 * spread:.0f} % of its mean (> {100 * MAX_TURN_SPREAD:g} %)"
            )
        )
    return True, None


def swimming_metrics(ds: xr.Dataset, config: Config) -> dict[str, Any]:
    """Speed, amplitudes, heading and steadiness of the last full cycle (spec §9).

    ``notes``: {metric: why it is null} for the metrics left undefined (docs/metrics.md)."""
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
    # steadiness of a turn: heading drift of each of the last three cycles (needs four cycles)
    drifts = []
    if swims and t1 - 4 * period >= t[0] - 1e-9:
        ends = [
            np.array([np.interp(t1 - k * period, t, com[:, i]) for i in range(2)])
            for k in range(5)
            if t1 - k * period >= t[0] - 1e-9
        ]
        steps = [ends[k] - ends[k + 1] for k in range(len(ends) - 1)]
        for a, b in zip(steps[1:], steps[:-1], strict=True):  # (earlier, later) cycle pairs
            drifts.append(float(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b)))
    spread = None
    if len(drifts) >= 3 and abs(np.mean(drifts)) > 1e-12:
        spread = float(np.ptp(drifts) / abs(np.mean(drifts)))
    speed_drift_per_cycle, n_cycles = speed_drift(ds, config)
    steady = (
        n_cycles >= 3
        and speed_drift_per_cycle is not None
        and speed_drift_per_cycle <= config.simulation.steady_tolerance
    )
    notes: dict[str, str] = {}
    if n_cycles < 3:
        notes["steady"] = f"only {n_cycles} complete cycle(s) recorded: steadiness needs three"
    turn, why = _steady_turn(steady, drift, spread)
    radius = None
    if turn and drift is not None:
        radius = dist / abs(drift) / length  # arc per cycle / angle per cycle
    elif why is not None:
        notes["turning_radius"] = why
    return {
        "swim_speed": dist / period / length,
        "steady": steady,
        "speed_drift_per_cycle": speed_drift_per_cycle,
        "turning_radius": radius,
        "head_amplitude": amp[0],
        "tail_amplitude": amp[1],
        "heading_drift": drift,
        "heading_drift_spread": spread,
        "heading": float(math.atan2(e[1], e[0])),
        "cycle_start_s": t0,
        "cycle_end_s": t1,
        "notes": notes,
    }
