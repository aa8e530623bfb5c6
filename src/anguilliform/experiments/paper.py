"""The reproduction held to the source: claims, analysis uncertainty, mechanism checks, summary.

Hooks for :mod:`anguilliform.experiments.reproduce`: :func:`extra_runs` adds the runs these sections need
(control at other c_ζ, for how the calibration moves under each analysis variant; 1-D damping and
taper sweeps, whose section is :mod:`.paper_mechanisms`); :func:`write_paper_json` writes
``paper.json``; the ``*_section`` functions add report sections to a
:class:`anguilliform.experiments.report.Report`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._version import provenance
from ..analysis.waves import VARIANTS
from ..config import load_config
from .claims import PREDICTIONS, RESOLUTION, claim_counts, evaluate_claims
from .report import Report
from .runs import RunSpec

__all__ = ["extra_runs", "write_paper_json"]

#: Control runs at these multiples of the shipped c_ζ: each variant's own calibration.
GAIN_FACTORS = (0.75, 0.875, 1.125, 1.25, 1.4)
#: 1-D mechanism sweeps (spec values; the control's own value is the control run).
DAMPINGS = (25.0, 100.0, 200.0, 350.0, 500.0)  # N s/m², control 50, no_damping 0
TAPERS = (0.2, 0.4, 0.6, 0.9)  # control 0.8, no_taper 0

MARK = {
    "reproduced": "✓ **reproduced**",
    "not reproduced": "✗ not reproduced",
    "calibrated": "◎ calibrated (the target, not a prediction)",
    "calibration missed": "✗ calibration missed",
    "qualitative: holds": "✓ **qualitative: holds**",
    "qualitative: fails": "✗ qualitative: fails",
    "not run": "– not run",
}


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
    out: Path, metrics: dict[str, dict[str, Any]], quick: bool = False, config: Any = None
) -> list[dict[str, Any]]:
    """Evaluate P1–P13 on the experiment metrics and write ``out/paper.json``.

    Its first key is ``mode`` ("quick": smoke-test numbers, or "full"), then the provenance of
    ``config`` (the control run's configuration: ``_version.provenance``). The counts are of the
    predictions P2–P13; P1, the calibration target, is ``claims_calibrated``."""
    records = evaluate_claims(metrics)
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
        **claim_counts(records),
        "claims": records,
    }
    write_text_atomic(
        out / "paper.json", json.dumps(doc, indent=1, ensure_ascii=False, default=float)
    )
    return records


def _f(x: Any, fmt: str = "{:.3f}") -> str:
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def _model_cell(r: dict[str, Any]) -> str:
    parts = []
    for p in r["parts"]:
        if p["kind"] == "quantitative" and "value" in p:
            u = p["uncertainty"]
            parts.append(f"{p['label']} {p['value']:.3f} [{u['min']:.3f}, {u['max']:.3f}]")
        else:
            parts.append(p.get("measured", ""))
    return "; ".join(parts)


def _published_cell(r: dict[str, Any]) -> str:
    q = [
        f"{p['label']} {p['published']:g}"
        for p in r["parts"]
        if p["kind"] == "quantitative" and "published" in p
    ]
    return "; ".join(q) if q else r["claim"]


def claims_table(records: list[dict[str, Any]], compact: bool = False) -> tuple[list, list]:
    """(header, rows) of the claims table; compact: the summary's five columns."""
    if compact:
        header = ["claim", "experiment", "published", "model [analysis range]", "verdict"]
        rows = []
        for r in records:
            q = [p for p in r["parts"] if p["kind"] == "quantitative" and "value" in p]
            if q:
                pub = ", ".join(f"{p['published']:g}" for p in q)
                mod = ", ".join(
                    f"{p['value']:.3f} [{p['uncertainty']['min']:.2f}–"
                    f"{p['uncertainty']['max']:.2f}]"
                    for p in q
                )
            else:
                pub, mod = r["claim"][:60] + ("…" if len(r["claim"]) > 60 else ""), "see below"
            v = MARK.get(r["verdict"], r["verdict"]) + (" †" if r.get("note") else "")
            rows.append([r["id"], f"`{r['experiment']}`", pub, mod, v])
        return header, rows
    header = [
        "claim",
        "experiment",
        "published",
        "model (default analysis) [min, max over variants]",
        "difference",
        "tolerance",
        "verdict",
    ]
    rows = []
    for r in records:
        diff = "; ".join(
            f"{p['difference']:+.3f}"
            for p in r["parts"]
            if p["kind"] == "quantitative" and "difference" in p
        )
        tol = "; ".join(
            f"±{p['tolerance']:.3f}"
            for p in r["parts"]
            if p["kind"] == "quantitative" and "tolerance" in p
        )
        verdict = MARK.get(r["verdict"], r["verdict"])
        if r.get("note"):
            verdict += f" ({r['note']})"
        rows.append(
            [
                r["id"],
                f"`{r['experiment']}`",
                _published_cell(r),
                _model_cell(r),
                diff or "–",
                tol or "criterion",
                verdict,
            ]
        )
    return header, rows


def claims_section(doc: Report, records: list[dict[str, Any]]) -> None:
    doc.h(2, "The source's claims")
    n = claim_counts(records)["claims_reproduced"]
    doc.p(
        f"**{n} of {len(PREDICTIONS)}** published predictions (experiments.md P2–P13) are "
        "reproduced under the defaults (the spec's reading, one calibration). P1, the control "
        "ratio 0.78, is the calibration target (c_ζ is root-found to meet it), not a prediction: "
        "its verdict is *calibrated* and it is not counted. Also in `paper.json`."
    )
    doc.p(
        "**Tolerance.** A published value printed with d decimals is held to its rounding "
        f"half-width 0.5·10⁻ᵈ plus the model's resolution {RESOLUTION} (at N = 21 the ratio moves "
        "by ~2 % on refinement to N = 84, see *Convergence*): ±0.020 for 0.78, ±0.065 for 0.9. "
        'Values given in words ("≈ 1", "nearly equal") are taken as printed to one decimal '
        "(±0.065). The model's value is the range of the wave-speed ratio over the analysis "
        "variants (*Analysis uncertainty*); a quantity is **reproduced** when the distance from "
        "the published value to that range is within the tolerance. † marks a claim reproduced "
        "only within the analysis uncertainty (the default analysis alone misses it); the "
        "variants that reach it are named."
    )
    header, rows = claims_table(records)
    doc.p("**Calibration target**")
    doc.table(
        header, [row for r, row in zip(records, rows, strict=True) if r["id"] not in PREDICTIONS]
    )
    doc.p("**Predictions**")
    doc.table(header, [row for r, row in zip(records, rows, strict=True) if r["id"] in PREDICTIONS])
    doc.p("**Criteria of the qualitative claims**, as measured:")
    items = []
    for r in records:
        for p in r["parts"]:
            if p["kind"] == "qualitative":
                ok = "holds" if p["passed"] else "fails"
                items.append(
                    f"- **{r['id']}** ({p['label']}): {p['criterion']}. Measured: "
                    f"{p.get('measured', '')} → {ok}."
                )
    doc.p("\n".join(items))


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
    n = claim_counts(records)["claims_reproduced"]
    c = metrics.get("control", {})
    g0 = gain if gain is not None else load_config("control").muscle.curvature_gain
    lines = [
        f"**{n} of {len(PREDICTIONS)} published predictions (P2–P13) reproduced** "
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
    doc.p("† reproduced only within the analysis uncertainty. Details: *The source's claims*.")
    doc.img(
        "figures/control_waves.png",
        "Control: passage of the activation (bars) and curvature (triangles) waves over the "
        "last cycle. Look at the slopes: the curvature wave (fitted lines) is slower than "
        "the activation wave, ratio 0.78.",
        "Activation bars and the loci of maximal convex and concave curvature along the body "
        "over one cycle of the control swimmer, with fitted wave-speed lines.",
    )
    doc.end_summary()
