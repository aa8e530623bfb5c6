"""The reproduction held to the source: claims, analysis uncertainty, mechanism checks, summary.

Hooks for :mod:`anguilliform.experiments.reproduce`: :func:`extra_runs` adds the runs these sections need
(control at other c_ζ, for how the calibration moves under each analysis variant; 1-D damping and
taper sweeps, whose section is :mod:`.paper_mechanisms`); :func:`write_paper_json` writes
``paper.json``; the ``*_section`` functions add report sections to a
:class:`anguilliform.experiments.report.Report`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._version import provenance
from ..analysis.waves import VARIANTS
from ..config import load_config
from .claims import RESOLUTION, claim_counts, evaluate_claims
from .paper_claims import claims_section, claims_table
from .paper_claims import fmt as _f
from .report import Report
from .resolution import attach_resolution
from .runs import RunSpec

__all__ = [
    "calibration_shift",
    "claims_section",
    "extra_runs",
    "summary",
    "uncertainty_section",
    "write_paper_json",
]

#: Control runs at these multiples of the shipped c_ζ: each variant's own calibration.
GAIN_FACTORS = (0.75, 0.875, 1.125, 1.25, 1.4)
#: 1-D mechanism sweeps (spec values; the control's own value is the control run).
DAMPINGS = (25.0, 100.0, 200.0, 350.0, 500.0)  # N s/m², control 50, no_damping 0
TAPERS = (0.2, 0.4, 0.6, 0.9)  # control 0.8, no_taper 0


def extra_runs(base: dict[str, Any], quick: bool = False) -> list[RunSpec]:
    """RunSpecs for the calibration-sensitivity and mechanism groups."""
    g0 = load_config("control").muscle.curvature_gain
    runs = []
    for f in GAIN_FACTORS if not quick else (0.875, 1.125):
        runs.append(
            RunSpec(
                f"calib_gain_{f:g}",
                "control",
                {**base, "muscle.curvature_gain": round(g0 * f, 6)},
                "calibration",
                f"c_ζ = {g0 * f:.4g}",
            )
        )
    for d in DAMPINGS if not quick else (200.0,):
        runs.append(
            RunSpec(
                f"mech_damping_{d:g}",
                "control",
                {**base, "body.damping": d},
                "mechanism",
                f"γ̄ = {d:g} N s/m²",
            )
        )
    for tp in TAPERS if not quick else (0.4,):
        runs.append(
            RunSpec(
                f"mech_taper_{tp:g}",
                "control",
                {**base, "body.taper": tp},
                "mechanism",
                f"taper {tp:g}",
            )
        )
    return runs


def write_paper_json(
    out: Path,
    metrics: dict[str, dict[str, Any]],
    quick: bool = False,
    config: Any = None,
    fine: dict[str, dict[str, Any]] | None = None,
    resolution: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Evaluate P1–P13 on the experiment metrics and write ``out/paper.json``.

    Its first key is ``mode`` ("quick": smoke-test numbers, or "full"), then the provenance of
    ``config`` (the control run's configuration: ``_version.provenance``). The counts are of the
    predictions P2–P13 (``headline``, the strict counts, and ``claims_reproduced``, their
    lenient sum); P1, the calibration target, is ``claims_calibrated``. ``fine``: the claims'
    experiments at N = 84 (recalibrated) under their experiment names; ``resolution``: what
    :func:`anguilliform.experiments.reproduce` says of them (``computed``, ``reason``,
    ``calibration``). Their results are each record's ``resolution`` and the top-level
    ``resolution`` (which the report's claims section reads back from the returned records'
    keys and ``resolution["headline_N84"]``)."""
    records = evaluate_claims(metrics)
    info = resolution or {"computed": False, "reason": "not computed"}
    top = attach_resolution(
        records,
        evaluate_claims(fine) if fine and info.get("computed") else None,
        bool(info.get("computed")),
        info.get("reason", ""),
        info.get("calibration"),
    )
    if resolution is not None:
        resolution.update(top)
    doc = {
        "mode": "quick" if quick else "full",
        **provenance(config),
        "source": "McMillen, Williams & Holmes (2008), PLoS Comput Biol 4(8): e1000157",
        "tolerance": {
            "rule": "published value printed with d decimals: 0.5·10^-d (rounding) + resolution; "
            "values in words ('≈ 1', 'nearly equal') as one decimal. A quantity is reproduced when "
            "the distance from the published value to the model's interval [min, max over the "
            "analysis variants] is within the tolerance.",
            "resolution": RESOLUTION,
            "two_decimals": 0.005 + RESOLUTION,
            "one_decimal_or_words": 0.05 + RESOLUTION,
        },
        "analysis_variants": {k: v.label for k, v in VARIANTS.items()},
        "verdicts": {
            "reproduced": "within the tolerance under the default analysis (the source's)",
            "within analysis uncertainty": "within it only under some other analysis variants "
            "(variants_reaching; analysis_spread: max - min over all variants)",
            "not reproduced": "outside it under every analysis variant",
            "calibrated": "P1, the calibration target: met by construction, counted in none",
            "verdict (the older key)": "reproduced under the analysis interval: reproduced or "
            "within analysis uncertainty; claims_reproduced counts those",
        },
        **claim_counts(records),
        "resolution": top,
        "claims": records,
    }
    write_text_atomic(
        out / "paper.json", json.dumps(doc, indent=1, ensure_ascii=False, default=float)
    )
    return records


def calibration_shift(
    specs: Sequence[Any],
    metrics: dict[str, dict[str, Any]],
    target: float = 0.78,
    gain: float | None = None,
) -> dict[str, float | None]:
    """c_ζ that each analysis variant would calibrate to (ratio = target), by interpolating the
    variant's ratio over the control runs at several c_ζ; None when the target is not bracketed."""
    runs = [s for s in specs if s.group == "calibration" and s.name in metrics]
    if "control" not in metrics or not runs:
        return {}
    g0 = gain if gain is not None else load_config("control").muscle.curvature_gain
    pts = sorted(
        [
            (g0, metrics["control"]),
            *((s.overrides["muscle.curvature_gain"], metrics[s.name]) for s in runs),
        ],
        key=lambda p: p[0],
    )
    out: dict[str, float | None] = {}
    for name in VARIANTS:
        gs = np.array([g for g, _ in pts])
        rs = np.array(
            [
                np.nan
                if m["wave_speed_ratio_variants"].get(name) is None
                else m["wave_speed_ratio_variants"][name]
                for _, m in pts
            ]
        )
        root = None
        for k in range(len(gs) - 1):  # nearest bracketing interval to g0
            r0, r1 = rs[k] - target, rs[k + 1] - target
            if np.isfinite(r0) and np.isfinite(r1) and r0 * r1 <= 0 and r0 != r1:
                cand = gs[k] + (gs[k + 1] - gs[k]) * r0 / (r0 - r1)
                if root is None or abs(cand - g0) < abs(root - g0):
                    root = float(cand)
        out[name] = root
    return out


def uncertainty_section(
    doc: Report,
    specs: Sequence[Any],
    metrics: dict[str, dict[str, Any]],
    experiments: list[str],
    gain: float | None = None,
) -> dict[str, float | None]:
    doc.h(2, "Analysis uncertainty")
    doc.p(
        "The source's analysis (spec §9) leaves choices open. The wave-speed ratio of every run "
        "is computed under each defensible variant (`wave_speed_ratio_variants` in the metrics); "
        "`default` is `wave_speed_ratio`, the one the calibration uses. The spread is the "
        "model's analysis uncertainty, and the claims' verdicts use it."
    )
    doc.table(["variant", "what changes"], [[f"`{k}`", v.label] for k, v in VARIANTS.items()])
    names = [n for n in experiments if n in metrics]
    header = ["experiment", *VARIANTS, "min", "max", "spread"]
    rows = []
    for n in names:
        v = metrics[n].get("wave_speed_ratio_variants") or {}
        lo, hi = metrics[n].get("wave_speed_ratio_min"), metrics[n].get("wave_speed_ratio_max")
        rows.append(
            [
                n,
                *(_f(v.get(k)) for k in VARIANTS),
                _f(lo),
                _f(hi),
                _f(None if lo is None or hi is None else hi - lo),
            ]
        )
    doc.table(header, rows)
    shift = calibration_shift(specs, metrics, gain=gain)
    if shift:
        g0 = gain if gain is not None else load_config("control").muscle.curvature_gain
        doc.p(
            f"**How the calibration moves.** c_ζ = {g0:g} is found with the default variant. "
            "Had the calibration used another variant, c_ζ would be (interpolated over control "
            "runs at " + ", ".join(f"{g0 * f:.3g}" for f in GAIN_FACTORS) + "):"
        )
        doc.table(
            ["variant", "c_ζ", "change"],
            [
                [
                    f"`{k}`",
                    _f(v, "{:.3f}"),
                    "outside the runs" if v is None else f"{100 * (v / g0 - 1):+.1f} %",
                ]
                for k, v in shift.items()
            ],
        )
    return shift


def summary(
    doc: Report,
    records: list[dict[str, Any]],
    metrics: dict[str, dict[str, Any]],
    shift: dict[str, float | None],
    quick: bool,
    reading: str | None = None,
    gain: float | None = None,
) -> None:
    """The one-screen summary: claims with verdicts, headline numbers, calibration, waves."""
    doc.begin_summary()
    doc.h(2, "Summary")
    head = claim_counts(records)["headline"]
    c = metrics.get("control", {})
    g0 = gain if gain is not None else load_config("control").muscle.curvature_gain
    lines = [
        f"**{head}** (P2–P13) "
        + (
            f"under the reading `{reading}` (fitted to the published ratios)"
            if reading
            else "under the defaults (the spec's reading of the source, nothing tuned per experiment)"
        )
        + (" — QUICK MODE: smoke-test numbers, not results." if quick else ".")
    ]
    if c:
        lines.append(
            f"**Control:** ratio {_f(c['wave_speed_ratio'])} (published 0.78; analysis range "
            f"{_f(c['wave_speed_ratio_min'])}–{_f(c['wave_speed_ratio_max'])}), swimming speed "
            f"{c['swim_speed']:.3f} BL/s (0.40), slip {_f(c['slip'])} (0.51), curvature wave "
            f"{_f(c['curvature_wave_speed'])} BL/s (0.78), phase lag {_f(c.get('phase_lag_24'))} → "
            f"{_f(c.get('phase_lag_76'))} of a cycle at 24 → 76 % (lamprey 0.10 → 0.23)"
            + ("" if c.get("steady", True) else "; NOT STEADY: transient metrics")
            + "."
        )
    known = [v for v in shift.values() if v is not None]
    cal = f"**Calibration:** one gain, c_ζ = {g0:g}, root-found so that the control ratio is " + (
        "0.78 under this reading (`readings-search`)"
        if reading
        else "0.78 (`anguilliform calibrate`)"
    )
    if known:
        cal += (
            f"; under the other analysis variants it would be {min(known):.2f}–"
            f"{max(known):.2f} ({100 * (min(known) / g0 - 1):+.0f} % to "
            f"{100 * (max(known) / g0 - 1):+.0f} %)"
        )
    lines.append(cal + ".")
    doc.p("  \n".join(lines))
    doc.table(*claims_table(records, compact=True))
    doc.p(
        "*reproduced*: within the tolerance under the default analysis (the source's); *within "
        "analysis uncertainty*: only under some other analysis variants; N = 84: every claim "
        "again with 84 links, recalibrated. Details: *The source's claims*."
    )
    doc.img(
        "figures/control_waves.png",
        "Control: passage of the activation (bars) and curvature (triangles) waves over the "
        "last cycle. Look at the slopes: the curvature wave (fitted lines) is slower than "
        "the activation wave, ratio 0.78.",
        "Activation bars and the loci of maximal convex and concave curvature along the body "
        "over one cycle of the control swimmer, with fitted wave-speed lines.",
    )
    doc.end_summary()
