"""The readings search's design: the axes of a reading, its points, its overrides, its own
calibration of c_ζ and the runner that scores it against the claims."""

from __future__ import annotations

import itertools
import math
import time
from typing import Any

import numpy as np

from ...config import ConfigError, load_config

__all__ = [
    "CATEGORICAL",
    "CONTINUOUS",
    "DISCRETE",
    "EXPERIMENTS",
    "FITTED_LABEL",
    "LHS_AXES",
    "calibrate_reading",
    "describe",
    "reading_overrides",
    "reading_points",
    "run_reading",
]

FITTED_LABEL = "fitted to the published ratios"

#: Discrete readings of spec §10 (axis values that depart from the defaults).
DISCRETE: dict[str, tuple[str, float]] = {
    "c_T = 2.7 (as printed)": ("tangential_coefficient", 2.7),
    "tangential law |v_par|^1/2 v_par": ("tangential_law", 1.0),
    "stiffness a b^3": ("stiffness_scaling", 1.0),
    "damping a b0 b^2": ("damping_scaling", 1.0),
    "link inertia as printed": ("link_inertia", 1.0),
    "alpha labels of (S 35)": ("alpha_labels", 1.0),
    "strain scale 0.6": ("strain_scale", 0.6),
    "muscle arm w = b": ("arm", 1.0),
    "P0 scaled with a b": ("stress_scaling", 1.0),
    "damping on phi-dot": ("damping_target", 1.0),
}

#: Axes of a reading: name -> (config key, value for code 0, value for code 1) for the
#: categorical ones; continuous ones map their number directly. Points hold numbers only.
CATEGORICAL: dict[str, tuple[str, Any, Any]] = {
    "tangential_law": ("fluid.tangential_law", "normal_velocity", "tangential_velocity"),
    "stiffness_scaling": ("body.stiffness_scaling", "ab2", "ab3"),
    "damping_scaling": ("body.damping_scaling", "ab3", "ab2"),
    "link_inertia": ("body.link_inertia", "rigid_link", "printed"),
    "alpha_labels": ("muscle.alpha_labels", "S30", "S35"),
    "arm": ("muscle.arm", "half_width", "full_width"),
    "stress_scaling": ("muscle.stress_scaling", "uniform", "area"),
    "damping_target": ("body.damping_target", "joint", "absolute"),
}
CONTINUOUS: dict[str, tuple[str, float, float, str]] = {  # key, low, high, scale
    "strain_scale": ("muscle.strain_scale", 0.4, 1.5, "linear"),
    "tangential_coefficient": ("fluid.tangential_coefficient", 1.35, 2.7, "linear"),
    "damping_factor": ("body.damping", 0.2, 5.0, "log"),  # × the control γ̄ (no_damping stays 0)
}
#: Axes of the space-filling design (continuous ones and categorical ones thresholded at ½).
LHS_AXES = (
    *CONTINUOUS,
    "stiffness_scaling",
    "damping_scaling",
    "damping_target",
    "arm",
    "stress_scaling",
)

#: Experiments each reading runs (the control is run by the calibration).
EXPERIMENTS = (
    "no_fluid",
    "no_taper",
    "no_damping",
    "no_lv",
    "no_lv_half",
    "no_length",
    "no_velocity",
    "freq_2hz",
    "stiff",
    "turn",
)


def reading_points(quick: bool = False, samples: int = 150, seed: int = 2026) -> list[dict]:
    """The search design: every §10 reading alone, every pair, and an LHS over :data:`LHS_AXES`.

    Each point is ``{"reading.<axis>": number}`` (categorical axes coded 0/1) plus
    ``"reading.id"``, its position in the design. Quick: the readings alone and 4 LHS points.
    """
    alone = [{f"reading.{a}": v} for a, v in DISCRETE.values()]
    pairs = (
        []
        if quick
        else [
            {f"reading.{a}": v, f"reading.{b}": w}
            for (a, v), (b, w) in itertools.combinations(DISCRETE.values(), 2)
        ]
    )
    from scipy.stats import qmc

    n = 4 if quick else samples
    u = qmc.LatinHypercube(d=len(LHS_AXES), seed=seed).random(n)
    lhs = []
    for row in u:
        pt: dict[str, float] = {}
        for axis, x in zip(LHS_AXES, row, strict=True):
            if axis in CONTINUOUS:
                _, lo, hi, scale = CONTINUOUS[axis]
                v = (
                    10 ** (math.log10(lo) + x * math.log10(hi / lo))
                    if scale == "log"
                    else lo + x * (hi - lo)
                )
                pt[f"reading.{axis}"] = round(float(v), 4)
            else:
                pt[f"reading.{axis}"] = float(x >= 0.5)
        lhs.append(pt)
    # interleave the pairs with the space-filling points, so that a partial search covers both
    mixed = [p for pair in itertools.zip_longest(lhs, pairs) for p in pair if p is not None]
    return [{**p, "reading.id": float(i)} for i, p in enumerate([*alone, *mixed])]


def reading_overrides(point: dict[str, Any]) -> dict[str, Any]:
    """Configuration overrides (dotted keys) of a design point (see :func:`reading_points`)."""
    control = load_config("control")
    out: dict[str, Any] = {}
    for k, v in point.items():
        axis = k.removeprefix("reading.")
        if axis == "id":
            continue
        if axis in CATEGORICAL:
            key, off, on = CATEGORICAL[axis]
            out[key] = on if float(v) >= 0.5 else off
        elif axis == "damping_factor":
            out["body.damping"] = control.body.damping * float(v)
        elif axis in CONTINUOUS:
            out[CONTINUOUS[axis][0]] = float(v)
        elif "." in k and not k.startswith("reading."):
            out[k] = v  # a plain configuration key
        else:
            raise ConfigError(
                f"{k} = {v!r}: unknown reading axis (known: {', '.join([*CATEGORICAL, *CONTINUOUS])})"
            )
    return out


def describe(point: dict[str, Any]) -> str:
    """A short label of a reading: the overrides that depart from the defaults."""
    over = reading_overrides(point)
    control = load_config("control").to_dict()
    parts = []
    for k, v in over.items():
        sec, key = k.split(".")
        if control[sec].get(key) != v:
            parts.append(f"{key}={v:g}" if isinstance(v, float) else f"{key}={v}")
    return ", ".join(parts) or "defaults"


def _experiment_overrides(preset: str, reading: dict[str, Any]) -> dict[str, Any]:
    """A reading applied to a preset. The damping magnitude scales the preset's own γ̄, so that
    ``no_damping`` keeps γ̄ = 0."""
    over = dict(reading)
    if "body.damping" in over:
        base = load_config(preset).body.damping
        over["body.damping"] = base * over["body.damping"] / load_config("control").body.damping
    return over


def calibrate_reading(
    reading: dict[str, Any], target: float = 0.78, tol: float = 5e-4, max_evals: int = 12
) -> tuple[float, dict[str, Any], list[tuple[float, float]]]:
    """c_ζ with the reading's control ratio = target: secant steps from the shipped value, then
    bisection once bracketed. Raises ValueError when it fails (recorded by the search)."""
    from ...driver import simulate

    evals: list[tuple[float, float]] = []
    cache: dict[float, dict[str, Any]] = {}

    def ratio(g: float) -> float:
        m = simulate(load_config("control", {**reading, "muscle.curvature_gain": g})).metrics()
        r = m["wave_speed_ratio"]
        if r is None or not math.isfinite(r):
            raise ValueError(f"c_zeta = {g:.4g}: no wave-speed ratio")
        cache[g] = m
        evals.append((g, float(r)))
        return float(r) - target

    g0 = load_config("control").muscle.curvature_gain
    a, fa = g0, ratio(g0)
    if abs(fa) < tol:
        return a, cache[a], evals
    b = g0 * (0.85 if fa > 0 else 1.2)  # the control ratio rises with c_ζ (measured)
    fb = ratio(b)
    # 1. secant steps (at most a factor 3) until the target is bracketed
    while fa * fb > 0 and abs(fb) >= tol and len(evals) < max_evals:
        slope = (fb - fa) / (b - a) if b != a else 0.0
        c = b - fb / slope if slope != 0 else b * 1.5
        c = float(np.clip(c, b / 3, b * 3))
        if not (0.1 <= c <= 2000):
            break
        a, fa, b, fb = b, fb, c, ratio(c)
    # 2. inside the bracket: regula falsi alternating with bisection (the ratio can jump where
    #    a curvature maximum changes sample, so plain regula falsi may stall)
    k = 0
    while fa * fb < 0 and abs(fb) >= tol and len(evals) < max_evals and abs(b - a) > 1e-3 * b:
        c = b - fb * (b - a) / (fb - fa) if k % 2 == 0 else 0.5 * (a + b)
        fc = ratio(c)
        if fa * fc < 0:
            b, fb = c, fc
        else:
            a, fa = c, fc
        k += 1
    # where the ratio jumps across the target (a curvature maximum changing sample) there is no
    # root: accept the closest point within 0.005 (the ratio is published to two digits)
    best = min(evals, key=lambda e: abs(e[1] - target))
    if abs(best[1] - target) <= max(tol, 5e-3):
        return best[0], cache[best[0]], evals
    raise ValueError(
        "calibration failed: ratios "
        + ", ".join(f"{r:.3f} at c_zeta {g:.3g}" for g, r in evals)
        + f" (target {target})"
    )


def run_reading(base: str, point: dict[str, Any], keep: str | None = None) -> dict[str, Any]:
    """Sweep-engine runner: calibrate one reading, run every experiment, score it.

    Never raises: a failed calibration or run is the row's status and error.
    """
    from ...driver import simulate
    from ..claims import count_calibrated, count_reproduced, evaluate_claims, ratio_distance

    t0 = time.perf_counter()
    row: dict[str, Any] = {"status": "ok", "error": "", "metrics": {}, "wall_time_s": 0.0}
    try:
        reading = reading_overrides(point)
        g, control, evals = calibrate_reading(reading)
    except Exception as exc:
        row.update(
            status="failed",
            error=f"{type(exc).__name__}: {exc}",
            wall_time_s=time.perf_counter() - t0,
        )
        return row
    metrics: dict[str, dict[str, Any]] = {"control": control}
    errors = []
    for name in EXPERIMENTS:
        over = {**_experiment_overrides(name, reading), "muscle.curvature_gain": g}
        try:
            metrics[name] = simulate(load_config(name, over)).metrics()
        except Exception as exc:  # one experiment failing leaves its claims "not run"
            errors.append(f"{name}: {type(exc).__name__}: {exc}")
    records = evaluate_claims(metrics)
    flat: dict[str, Any] = {
        "curvature_gain": g,
        "calibration_runs": len(evals),
        "calibration_residual": control["wave_speed_ratio"] - 0.78,  # not None: calibrated
        # of the 13, P1 (met by each reading's own calibration) included: comparable with the
        # searches recorded before P1 had its own verdict
        "claims_reproduced": count_reproduced(records) + count_calibrated(records),
        "ratio_distance": ratio_distance(metrics),
        "control_swim_speed": control["swim_speed"],
        "control_slip": control["slip"],
    }
    for name, m in metrics.items():
        flat[f"ratio.{name}"] = m.get("wave_speed_ratio")
        flat[f"ratio_min.{name}"] = m.get("wave_speed_ratio_min")
        flat[f"ratio_max.{name}"] = m.get("wave_speed_ratio_max")
    for r in records:
        flat[f"claim.{r['id']}"] = float(
            r["verdict"] in ("reproduced", "qualitative: holds", "calibrated")
        )
    row["metrics"] = flat
    row["records"] = records
    if errors:
        row["error"] = "; ".join(errors)
    row["wall_time_s"] = time.perf_counter() - t0
    return row
