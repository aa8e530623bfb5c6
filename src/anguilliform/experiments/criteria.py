"""The measured criteria of the source's qualitative claims (P3, P4, P10, P13) and the model's
ratio interval over the analysis variants, which :mod:`.claims` holds the claims to."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..analysis.swimming import MAX_TURN_SPREAD, MIN_TURN_DRIFT

__all__ = ["p3_lag_profile", "p4_no_fluid", "p10_rostral_lags", "p13_steady_turn", "ratio_interval"]

Metrics = Mapping[str, Mapping[str, Any]]  # experiment -> its metrics


def ratio_interval(m: Mapping[str, Any], scale: float = 1.0) -> tuple[float, float]:
    """[min, max] of the wave-speed ratio over the analysis variants (times ``scale``)."""
    vs = [v for v in (m.get("wave_speed_ratio_variants") or {}).values() if v is not None]
    vs = vs or [m["wave_speed_ratio"]]
    if None in vs:
        why = (m.get("notes") or {}).get("wave_speed_ratio", "undefined for this run")
        raise ValueError(f"no wave-speed ratio: {why}")
    return scale * min(vs), scale * max(vs)


def p3_lag_profile(m: Metrics) -> tuple[bool, str]:
    """P3 (experiments.md): control's phase lag (cycles) rises from 24 % to 76 % of the body,
    stays below the lamprey's 0.10 and 0.23 there, and its gradient per body length is within a
    factor 2 of the lamprey's. Returns (holds, the measured values as text)."""
    c = m["control"]
    a, b = c["phase_lag_24"], c["phase_lag_76"]
    grad, lam = (b - a) / 0.52, (0.23 - 0.10) / 0.52
    ok = b > a and a < 0.10 and b < 0.23 and 0.5 <= grad / lam <= 2.0
    return ok, (
        f"lag {a:.3f} (24 %) → {b:.3f} (76 %); gradient {grad:.3f} per BL "
        f"= {grad / lam:.2f} × the lamprey's {lam:.3f}"
    )


def p4_no_fluid(m: Metrics) -> tuple[bool, str]:
    """P4: no_fluid's wave-speed ratio < 1 under every analysis variant, the local curvature
    wave slowest between 0.25 and 0.75 body lengths, and at least 5 % faster again at the tail.
    Returns (holds, the measured values as text)."""
    n = m["no_fluid"]
    hi = ratio_interval(n)[1]
    pos, tail = n["curvature_wave_local_min_position"], n["curvature_wave_tail_slowness"]
    ok = hi < 1.0 and 0.25 <= pos <= 0.75 and tail <= 1 / 1.05
    return ok, (
        f"ratio ≤ {hi:.3f} under every analysis variant; local wave speed slowest at "
        f"{pos:.2f} l; passage time per length at the tail end {tail:.2f} × its maximum"
    )


def p10_rostral_lags(m: Metrics) -> tuple[bool, str]:
    """P10 (its qualitative part): no_velocity's mean phase lag over the front half (cycles)
    below control's, and the lag at the most rostral active joint at most 0.01 cycle.
    Returns (holds, the measured values as text)."""
    v, c = m["no_velocity"], m["control"]
    fv, fc, r = v["phase_lag_front_mean"], c["phase_lag_front_mean"], v["phase_lag_rostral"]
    ok = fv < fc and r <= 0.01
    return ok, (
        f"mean lag over s ≤ 0.5 l {fv:.3f} (control {fc:.3f}); lag at the most rostral active "
        f"joint {r:.3f} (control {c['phase_lag_rostral']:.3f})"
    )


def p13_steady_turn(m: Metrics) -> tuple[bool, str]:
    """P13: turn's heading drift (rad per cycle) at least MIN_TURN_DRIFT in magnitude, its
    spread over the last cycles at most MAX_TURN_SPREAD (analysis.swimming), and the speed
    steady. Returns (holds, the measured values as text)."""
    t = m["turn"]
    d, sp, rad = t["heading_drift"], t["heading_drift_spread"], t["turning_radius"]
    steady = t.get("steady", True)  # the steady-turn criterion of analysis.swimming
    ok = (
        bool(steady)
        and d is not None
        and abs(d) >= MIN_TURN_DRIFT - 1e-12
        and sp is not None
        and sp <= MAX_TURN_SPREAD
    )
    sp_txt = "undefined (fewer than four cycles)" if sp is None else f"{100 * sp:.1f} %"
    rad_txt = "–" if rad is None else f"{rad:.2f} BL"
    return ok, (
        f"heading change {math.degrees(d or 0.0):.2f}° per cycle, spread over the last three "
        f"cycles {sp_txt} of its mean; turning radius {rad_txt}"
        + ("" if steady else "; the swimming speed is not steady (transient)")
    )
