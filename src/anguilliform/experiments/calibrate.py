"""The one calibration (spec §7): c_ζ such that the control wave-speed ratio is 0.78.

(S 37) as printed is not dimensionally consistent; the spec writes it with one dimensionless gain
c_ζ, fixed once on the control case and the default interpretations, by root finding on the
curvature/activation wave-speed ratio. Nothing else is calibrated, and nothing per experiment.

``calibrate(preset, overrides=...)`` (``anguilliform calibrate PRESET --set k=v --n-links N``)
recalibrates c_ζ for a modified body or a finer chain: the same target, another configuration.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from scipy.optimize import brentq

from ..config import load_config
from ..driver import simulate

__all__ = ["TARGET_RATIO", "CalibrationResult", "calibrate"]

#: The source's headline result for the control case (experiments.md).
TARGET_RATIO = 0.78


@dataclass(frozen=True)
class CalibrationResult:
    curvature_gain: float
    metrics: dict[str, Any]
    evaluations: list[tuple[float, float]]  # (c_zeta, ratio) pairs tried


def calibrate(
    preset: str = "control",
    *,
    target: float = TARGET_RATIO,
    bracket: tuple[float, float] = (5.0, 60.0),
    xtol: float = 1e-4,
    overrides: dict[str, Any] | None = None,
) -> CalibrationResult:
    """Find c_ζ in ``bracket`` with wave_speed_ratio(c_ζ) = target, by Brent's method.

    ``preset`` (a name or a TOML file) with ``overrides`` (``{"section.key": value}``, as
    ``load_config``; e.g. ``{"simulation.n_links": 84}``) is the configuration calibrated; each
    evaluation sets ``muscle.curvature_gain`` on top of it.
    """
    evals: list[tuple[float, float]] = []
    # brentq re-evaluates the bracket's ends and may return a point it tried: one run per c_ζ.
    runs: dict[float, dict[str, Any]] = {}

    def metrics(g: float) -> dict[str, Any]:
        if g not in runs:
            cfg = load_config(preset, {**(overrides or {}), "muscle.curvature_gain": g})
            runs[g] = simulate(cfg).metrics()
        return runs[g]

    def ratio(g: float) -> float:
        fresh = g not in runs
        m = metrics(g)
        if m["wave_speed_ratio"] is None:
            why = m["notes"].get("wave_speed_ratio", "undefined")
            raise ValueError(f"c_zeta = {g:.4g}: no wave-speed ratio ({why})")
        r = float(m["wave_speed_ratio"])
        if fresh:
            evals.append((g, r))
        return r - target

    lo, hi = bracket
    f_lo, f_hi = ratio(lo), ratio(hi)
    if f_lo * f_hi > 0:
        raise ValueError(
            f"curvature_gain bracket [{lo}, {hi}] gives ratios {f_lo + target:.4f}, {f_hi + target:.4f}: "
            f"the target {target} is not bracketed"
        )
    g = brentq(ratio, lo, hi, xtol=xtol)
    return CalibrationResult(g, metrics(g), evals)
