"""The mechanism checks of the reproduction report: the source's conclusion that damping, taper
and the muscles' length and velocity dependence create the wave-speed difference, each tested by a
1-D sweep (the runs: :func:`.paper.extra_runs`) or by the experiments without them."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..config import load_config
from .report import Report

__all__ = ["mechanism_section"]


def mechanism_section(
    doc: Report,
    specs: Sequence[Any],
    metrics: dict[str, dict[str, Any]],
    figs: Path,
    save: Any,
    reading: str | None = None,
) -> list[str]:
    """Ratio vs damping, ratio vs taper, work with and without length/velocity dependence."""
    from ..viz.reproduce import plot_mechanism

    mech = {s.name: s for s in specs if s.group == "mechanism" and s.name in metrics}
    if "control" not in metrics or not mech:
        return []
    doc.h(2, "Mechanism checks")
    under = (
        f"the reading `{reading}` (fitted to the published ratios)"
        if reading
        else "the defaults (the spec's reading)"
    )
    doc.p(
        "The source concludes that passive damping, body taper and the muscles' nonlinear "
        "(length and velocity) dependence together create the difference between the curvature "
        f"and activation waves. Each is tested by a 1-D sweep under {under} (c_ζ fixed). "
        "A conclusion is *supported* when removing the ingredient produces "
        "at least half the published effect on the ratio."
    )
    cfg = load_config("control")
    sweeps = [
        _sweep(
            mech,
            metrics,
            "body.damping",
            cfg.body.damping,
            "no_damping",
            "damping γ̄ (N s/m²)",
            0.96,
            "damping",
        ),
        _sweep(
            mech,
            metrics,
            "body.taper",
            cfg.body.taper,
            "no_taper",
            "taper (b(l) = b₀(1 − taper))",
            1.0,
            "taper",
        ),
    ]
    sentences = [_sweep_sentence(s, metrics["control"], under) for s in sweeps]
    wk: list[str] = [
        n for n in ("control", "no_length", "no_velocity", "no_lv", "no_lv_half") if n in metrics
    ]
    work = {n: {k: metrics[n][f"work_{k}"] for k in ("positive", "negative", "net")} for n in wk}
    save(
        plot_mechanism(sweeps, work),
        "mechanism_sweeps",
        "Mechanism checks. Left: ratio against damping γ̄ (look for the rise towards the "
        "published 0.96 as γ̄ → 0). Middle: ratio against taper (look for the approach to 1 "
        "without taper). Right: total muscle work per cycle with and without length/velocity "
        "dependence (look at how much more net work the linear muscles do).",
        "Three panels: wave-speed ratio against damping from 0 to 500 N s/m², ratio against "
        "taper from 0 to 0.9, and bars of positive, negative and net muscle work for control, "
        "no_length, no_velocity, no_lv and no_lv_half.",
    )
    if {"no_lv", "no_lv_half"} <= set(metrics):
        sentences.append(_lv_sentence(metrics, under))
    doc.p("\n\n".join(sentences))
    return sentences


def _sweep(
    mech: dict[str, Any],
    metrics: dict[str, dict[str, Any]],
    key: str,
    base_val: float,
    zero_run: str,
    xlabel: str,
    published_zero: float,
    name: str,
) -> dict[str, Any]:
    """A 1-D sweep of ``key``: the control, the sweep runs and the run without the ingredient
    (at 0), sorted by the value; ratio and its analysis range at each."""
    c = metrics["control"]
    pts = [(base_val, c)] + [
        (s.overrides[key], metrics[n]) for n, s in mech.items() if key in s.overrides
    ]
    if zero_run in metrics:
        pts.append((0.0, metrics[zero_run]))
    pts.sort(key=lambda p: p[0])
    return {
        "x": np.array([p[0] for p in pts]),
        "ratio": np.array([_nan_if_none(p[1]["wave_speed_ratio"]) for p in pts]),
        "lo": [p[1].get("wave_speed_ratio_min") for p in pts],
        "hi": [p[1].get("wave_speed_ratio_max") for p in pts],
        "base": base_val,
        "published_zero": published_zero,
        "name": name,
        "xlabel": xlabel,
    }


def _sweep_sentence(s: dict[str, Any], c: dict[str, Any], under: str) -> str:
    """Supported when removing the ingredient gives at least half the published rise of the
    ratio (from the control's 0.78 to the published value without it)."""
    x, y, name, pub_zero = s["x"], s["ratio"], s["name"], s["published_zero"]
    r0 = float(y[x == 0.0][0]) if (x == 0.0).any() else math.nan
    effect = (r0 - _nan_if_none(c["wave_speed_ratio"])) / (pub_zero - 0.78)
    ok = effect >= 0.5
    return (
        f"**{name.capitalize()} is necessary for the difference: "
        f"{'supported' if ok else 'not supported'} by the model under {under}.** Without "
        f"{name} the ratio is {r0:.3f} (control {_nan_if_none(c['wave_speed_ratio']):.3f}; published "
        f"{pub_zero:g}): {100 * effect:.0f} % of the published rise. Over the sweep the ratio "
        f"spans {np.nanmin(y):.3f}–{np.nanmax(y):.3f}."
    )


def _lv_sentence(metrics: dict[str, dict[str, Any]], under: str) -> str:
    """The muscles' nonlinearity: the ratio (published ≈ 1) and work without it."""
    c, lv, half = metrics["control"], metrics["no_lv"], metrics["no_lv_half"]
    r_lv, r_c = _nan_if_none(lv["wave_speed_ratio"]), _nan_if_none(c["wave_speed_ratio"])
    r_eff = (r_lv - r_c) / (1.0 - 0.78)
    ok = r_eff >= 0.5
    return (
        f"**The muscles' nonlinearity is necessary for the difference: "
        f"{'supported' if ok else 'not supported'} by the model under {under}.** "
        f"Without length and velocity dependence the ratio is {r_lv:.3f} "
        f"({100 * r_eff:.0f} % of the published rise to ≈ 1) and the muscles do "
        f"{lv['work_net'] / c['work_net']:.1f}× the control's net work "
        f"({1e3 * lv['work_net']:.3f} vs {1e3 * c['work_net']:.3f} mJ per cycle); at half the "
        f"force density (`no_lv_half`) the ratio is {half['wave_speed_ratio']:.3f}, the net "
        f"work {half['work_net'] / c['work_net']:.2f}× and the speed "
        f"{half['swim_speed'] / c['swim_speed']:.2f}× the control's."
    )


def _nan_if_none(x: Any) -> float:
    """A metric as a float, NaN where it is null (a transient or no travelling wave)."""
    return math.nan if x is None else float(x)
