"""The report's claims tables: the strict verdicts (:mod:`.verdicts`), the headline counts and the
claims at N = 21 and N = 84 (:mod:`.resolution`)."""

from __future__ import annotations

import math
from typing import Any

from .claims import PREDICTIONS, RESOLUTION, claim_counts
from .report import Report

__all__ = [
    "STRICT_MARK",
    "claims_section",
    "claims_table",
    "fmt",
    "results_paragraph",
    "verdict_cell",
]

#: How each strict verdict is shown.
STRICT_MARK = {
    "reproduced": "✓ **reproduced**",
    "within analysis uncertainty": "≈ within analysis uncertainty",
    "not reproduced": "✗ not reproduced",
    "calibrated": "◎ calibrated (the target, not a prediction)",
    "calibration missed": "✗ calibration missed",
    "not run": "– not run",
}


def fmt(x: Any, form: str = "{:.3f}") -> str:
    """A number, or "–" for None and non-finite values."""
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else form.format(x)


def verdict_cell(r: dict[str, Any], detail: bool = True) -> str:
    """The strict verdict; for ``within analysis uncertainty`` the variants that reach the claim
    and the spread of its numbers over the variants."""
    v = r.get("strict_verdict", r["verdict"])
    cell = STRICT_MARK.get(v, v)
    if v == "within analysis uncertainty" and detail:
        names = ", ".join(f"`{x}`" for x in r.get("variants_reaching") or []) or "–"
        spread = ", ".join(
            f"{k} {s:.3f}" for k, s in (r.get("analysis_spread") or {}).items() if s is not None
        )
        cell += f" (reached by {names}; spread {spread})"
    return cell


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


def _n84_cell(r: dict[str, Any]) -> str:
    """The claim at N = 84 (recalibrated): its numbers and strict verdict, flagged when the
    verdict differs from N = 21's."""
    res = r.get("resolution") or {}
    fine = res.get("N84")
    if not fine:
        return "–"
    vals = ", ".join(fmt(x) for x in fine.get("values", {}).values())
    v = fine["strict_verdict"]
    short = {"within analysis uncertainty": "≈ within uncertainty", "calibrated": "◎ calibrated"}
    text = (vals + " " if vals else "") + short.get(v, STRICT_MARK.get(v, v))
    return text + (" — **changes with N**" if res.get("changes_with_N") else "")


def claims_table(records: list[dict[str, Any]], compact: bool = False) -> tuple[list, list]:
    """(header, rows) of the claims table; compact: the summary's columns."""
    if compact:
        header = [
            "claim",
            "experiment",
            "published",
            "model [analysis range]",
            "verdict",
            "N = 84 (recalibrated)",
        ]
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
            rows.append(
                [
                    r["id"],
                    f"`{r['experiment']}`",
                    pub,
                    mod,
                    verdict_cell(r, detail=False),
                    _n84_cell(r),
                ]
            )
        return header, rows
    header = [
        "claim",
        "experiment",
        "published",
        "model (default analysis) [min, max over variants]",
        "difference",
        "tolerance",
        "verdict",
        "N = 84 (recalibrated)",
    ]
    rows = []
    for r in records:
        q = [p for p in r["parts"] if p["kind"] == "quantitative" and "difference" in p]
        diff = "; ".join(f"{p['difference']:+.3f}" for p in q)
        tol = "; ".join(f"±{p['tolerance']:.3f}" for p in q)
        rows.append(
            [
                r["id"],
                f"`{r['experiment']}`",
                _published_cell(r),
                _model_cell(r),
                diff or "–",
                tol or "criterion",
                verdict_cell(r),
                _n84_cell(r),
            ]
        )
    return header, rows


def claims_section(
    doc: Report, records: list[dict[str, Any]], resolution: dict[str, Any] | None = None
) -> None:
    """The claims held to the model: the headline, the tolerance and verdict rules, the tables,
    the resolution note and the measured criteria."""
    doc.h(2, "The source's claims")
    doc.p(
        f"**{claim_counts(records)['headline']}** (experiments.md P2–P13; the defaults: the "
        "spec's reading, one calibration). P1, the control ratio 0.78, is the calibration target "
        "(c_ζ is root-found to meet it), not a prediction: its verdict is *calibrated* and it is "
        "counted in none of the three. Also in `paper.json`."
    )
    doc.p(
        "**Tolerance.** A published value printed with d decimals is held to its rounding "
        f"half-width 0.5·10⁻ᵈ plus the model's resolution {RESOLUTION} (at N = 21 the ratio moves "
        "by ~2 % on refinement to N = 84, see *Convergence*): ±0.020 for 0.78, ±0.065 for 0.9. "
        'Values given in words ("≈ 1", "nearly equal") are taken as printed to one decimal '
        "(±0.065). **Verdicts.** *reproduced*: within the tolerance under the default analysis, "
        "the source's (spline of the joint angles, extrema of curvature, linear regression of "
        "their passage); *within analysis uncertainty*: within it only under some other variants "
        "of the analysis (*Analysis uncertainty*; named, with the spread of the model's value "
        "over all variants); *not reproduced*: outside it under every variant. A qualitative "
        "claim is reproduced when its measured criterion holds."
    )
    header, rows = claims_table(records)
    doc.p("**Calibration target**")
    doc.table(
        header, [row for r, row in zip(records, rows, strict=True) if r["id"] not in PREDICTIONS]
    )
    doc.p("**Predictions**")
    doc.table(header, [row for r, row in zip(records, rows, strict=True) if r["id"] in PREDICTIONS])
    _resolution_note(doc, records, resolution)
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


def _resolution_note(
    doc: Report, records: list[dict[str, Any]], resolution: dict[str, Any] | None
) -> None:
    """What the N = 84 column is, its headline and the verdicts that change with N."""
    if not resolution or not resolution.get("computed"):
        why = (resolution or {}).get("reason") or "not computed"
        doc.p(f"**Resolution.** The N = 84 column is empty: {why}.")
        return
    cal = resolution["calibration"]
    moved = [r["id"] for r in records if (r.get("resolution") or {}).get("changes_with_N")]
    doc.p(
        f"**Resolution.** The column *N = 84* repeats every claim with 84 links (the source: the "
        "discrete model approaches the rod for N = O(100)), recalibrated by the package's one "
        f"calibration (c_ζ = {cal['curvature_gain']:.4g} at N = 84, against "
        f"{cal['curvature_gain_N21']:.4g} at N = 21; control ratio {cal['ratio']:.3f}). At "
        f"N = 84: {resolution['headline_N84']}. "
        + (
            f"Verdicts that change with N: {', '.join(moved)}."
            if moved
            else "No verdict changes with N."
        )
    )


def _ratio_text(r: dict[str, Any]) -> str:
    q = [p for p in r["parts"] if p["kind"] == "quantitative" and "value" in p]
    return ", ".join(f"{p['label']} {p['value']:.3f} vs {p['published']:g}" for p in q)


def results_paragraph(paper: dict[str, Any], source: str = "reproduction/paper.json") -> str:
    """The README's results headline, written from a ``paper.json`` (never by hand): the
    strict counts, the claims within the analysis uncertainty (their variants), those not
    reproduced (model vs published) and the N = 84 headline."""
    recs = [r for r in paper["claims"] if r["id"] in PREDICTIONS]
    within = [r for r in recs if r["strict_verdict"] == "within analysis uncertainty"]
    missed = [r for r in recs if r["strict_verdict"] == "not reproduced"]
    lines = [
        f"Held to the source's 13 published claims (experiments.md P1–P13; `{source}`, "
        f"mode {paper['mode']}): **{paper['headline']}**. P1 is the calibration target "
        "(calibrated, counted in none)."
    ]
    if within:
        lines.append(
            "Within the analysis uncertainty only (the default analysis misses them; the "
            "variants that reach them): "
            + "; ".join(
                f"{r['id']} (`{r['experiment']}`, {_ratio_text(r) or 'criterion'}: "
                + ", ".join(f"`{v}`" for v in r.get("variants_reaching") or [])
                + ")"
                for r in within
            )
            + "."
        )
    if missed:
        lines.append(
            "Not reproduced: "
            + "; ".join(
                f"{r['id']} (`{r['experiment']}`, {_ratio_text(r) or 'criterion fails'})"
                for r in missed
            )
            + "."
        )
    res = paper.get("resolution") or {}
    if res.get("computed"):
        moved = res.get("verdicts_changing_with_N") or []
        lines.append(
            f"At N = 84 links (recalibrated, c_ζ = {res['curvature_gain']['N84']:.4g}): "
            f"{res['headline_N84']}"
            + (
                f"; verdicts that change with N: {', '.join(moved)}."
                if moved
                else "; no verdict changes with N."
            )
        )
    else:
        lines.append(f"N = 84: {res.get('reason') or 'not computed'}.")
    return "\n".join(lines)
