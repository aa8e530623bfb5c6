"""The source's published claims P1–P13 (experiments.md) and the model's verdict on each.

Every claim is held to the metrics of the runs (``Result.metrics()``), never to anything tuned per
experiment. A claim has one or more *parts*: a published number the model's value is compared
with, or a measured criterion (for the qualitative claims). The verdict uses the model's analysis
uncertainty: the wave-speed ratio is not one number but the range of ``wave_speed_ratio_variants``
(the defensible readings of the source's analysis, :data:`anguilliform.analysis.metrics.VARIANTS`).

Tolerance (defined once, :func:`tolerance`)
    A published value printed with d decimals is held to its rounding half-width, 0.5 · 10⁻ᵈ, plus
    the model's resolution :data:`RESOLUTION` = 0.015: at the source's N = 21 links the ratio is
    known to ~2 % (it moves by +1 % at N = 42 and +2.4 % at N = 84, docs/reproduction.md), i.e.
    0.015 on a ratio of 0.78. Values given in words ("≈ 1", "nearly equal") are taken as printed to
    one decimal. So: 0.78 → ±0.02, 0.9 → ±0.065, "≈ 1" → ±0.065.
    A part is *reproduced* when the distance from the published value to the model's interval
    [min, max over the analysis variants] is within the tolerance.

Strict verdicts (:func:`strict_verdict`, the headline's)
    ``reproduced``: every part holds under the default analysis (the source's: spline of the joint
    angles, extrema of curvature, linear regression of their passage); ``within analysis
    uncertainty``: every part holds, some only under other analysis variants (named); ``not
    reproduced``: some part misses under every variant. P1, the calibration target, is
    ``calibrated`` (or ``calibration missed``) and counted in none of the three.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from .criteria import p3_lag_profile, p4_no_fluid, p10_rostral_lags, p13_steady_turn
from .criteria import ratio_interval as _ratio_interval
from .verdicts import STRICT_VERDICTS, strict_counts, strict_verdict, variants_reaching
from .verdicts import headline as _headline

__all__ = [
    "CLAIMS",
    "PREDICTIONS",
    "RESOLUTION",
    "STRICT_VERDICTS",
    "Claim",
    "Criterion",
    "Quantity",
    "claim_counts",
    "count_calibrated",
    "count_reproduced",
    "evaluate_claims",
    "headline",
    "part_reproduced",
    "strict_verdict",
    "tolerance",
]

#: Model resolution added to every tolerance (ratio change from N = 21 to N = 84 is ~2 %).
RESOLUTION = 0.015

Metrics = Mapping[str, Mapping[str, Any]]  # experiment -> its metrics


def tolerance(decimals: int) -> float:
    """Tolerance of a published value printed with ``decimals`` decimals (see the module doc)."""
    return 0.5 * 10.0 ** (-decimals) + RESOLUTION


def part_reproduced(interval: tuple[float, float], published: float, tol: float) -> bool:
    """True when the distance from ``published`` to the model's interval is at most ``tol``."""
    lo, hi = min(interval), max(interval)
    dist = 0.0 if lo <= published <= hi else min(abs(lo - published), abs(hi - published))
    return dist <= tol + 1e-12


@dataclass(frozen=True)
class Quantity:
    """A published number: the model's value and its interval under the analysis variants."""

    label: str
    experiment: str
    published: float
    decimals: int  # decimals printed by the source (1 for values in words, "≈ 1")
    value: Callable[[Metrics], float]
    interval: Callable[[Metrics], tuple[float, float]]
    unit: str = ""
    variants: Callable[[Metrics], Mapping[str, float | None]] | None = None

    def evaluate(self, metrics: Metrics) -> dict[str, Any]:
        raw = self.value(metrics)
        if raw is None:  # a null metric (its reason in the run's notes)
            raise ValueError(f"{self.label} is null for {self.experiment}")
        v = float(raw)
        lo, hi = self.interval(metrics)
        tol = tolerance(self.decimals)
        within = {}  # analysis variant -> within the tolerance on its own
        if self.variants is not None:
            within = {
                k: abs(x - self.published) <= tol + 1e-12
                for k, x in self.variants(metrics).items()
                if x is not None
            }
        return {
            "kind": "quantitative",
            "label": self.label,
            "experiment": self.experiment,
            "value": v,
            "published": self.published,
            "difference": v - self.published,
            "uncertainty": {"min": lo, "max": hi},
            "tolerance": tol,
            "unit": self.unit,
            "passed": part_reproduced((lo, hi), self.published, tol),
            "passed_default": abs(v - self.published) <= tol + 1e-12,
            "variants_within": sorted(k for k, ok in within.items() if ok),
        }


@dataclass(frozen=True)
class Criterion:
    """A measured criterion for a qualitative statement: ``test`` returns (holds, what was measured)."""

    label: str
    criterion: str
    test: Callable[[Metrics], tuple[bool, str]]

    def evaluate(self, metrics: Metrics) -> dict[str, Any]:
        ok, measured = self.test(metrics)
        return {
            "kind": "qualitative",
            "label": self.label,
            "criterion": self.criterion,
            "measured": measured,
            "passed": bool(ok),
        }


@dataclass(frozen=True)
class Claim:
    id: str
    experiment: str
    claim: str  # the source's claim, as in experiments.md
    parts: tuple[Quantity | Criterion, ...]
    calibration: bool = False  # the calibration target (P1): held by construction, no prediction

    def evaluate(self, metrics: Metrics) -> dict[str, Any]:
        """The claim's record: parts, headline value, uncertainty and verdict (paper.json)."""
        need = {self.experiment} | {p.experiment for p in self.parts if isinstance(p, Quantity)}
        base = {"id": self.id, "experiment": self.experiment, "claim": self.claim}
        missing = sorted(n for n in need if n not in metrics)
        if missing:
            return {
                **base,
                "verdict": "not run",
                "value": None,
                "published": None,
                "difference": None,
                "uncertainty": None,
                "tolerance": None,
                "criterion": f"missing run(s): {', '.join(missing)}",
                "parts": [],
                "strict_verdict": "not run",
                "variants_reaching": [],
                "analysis_spread": {},
            }
        parts = []
        for p in self.parts:
            try:
                parts.append(p.evaluate(metrics))
            except (KeyError, TypeError, ValueError) as exc:  # a metric undefined for the run
                parts.append(
                    {
                        "kind": "qualitative" if isinstance(p, Criterion) else "quantitative",
                        "label": p.label,
                        "passed": False,
                        "criterion": getattr(p, "criterion", ""),
                        "measured": f"undefined ({type(exc).__name__}: {exc})",
                    }
                )
        quant = [p for p in parts if p["kind"] == "quantitative"]
        ok = all(p["passed"] for p in parts)
        if self.calibration:
            verdict = "calibrated" if ok else "calibration missed"
        elif quant:
            verdict = "reproduced" if ok else "not reproduced"
        else:
            verdict = "qualitative: holds" if ok else "qualitative: fails"
        head = quant[0] if quant else {}
        crit = "; ".join(p["criterion"] for p in parts if p["kind"] == "qualitative")
        # "reproduced" only thanks to the analysis uncertainty: say under which variants
        only = sorted({v for p in quant if not p["passed_default"] for v in p["variants_within"]})
        note = ""
        if ok and quant and not all(p["passed_default"] for p in quant):
            note = "only within the analysis uncertainty" + (
                f" ({', '.join(only)})" if only else ""
            )
        rec = {
            **base,
            "verdict": verdict,
            "note": note,
            "value": head.get("value"),
            "published": head.get("published"),
            "difference": head.get("difference"),
            "uncertainty": head.get("uncertainty"),
            "tolerance": head.get("tolerance"),
            "criterion": crit or None,
            "parts": parts,
        }
        rec["strict_verdict"] = strict_verdict(rec)
        rec["variants_reaching"] = variants_reaching(quant)
        rec["analysis_spread"] = {
            p["label"]: p["uncertainty"]["max"] - p["uncertainty"]["min"]
            for p in quant
            if "uncertainty" in p
        }
        return rec


# ---- the claims ------------------------------------------------------------------------------


def _ratio(experiment: str, label: str, published: float, decimals: int) -> Quantity:
    return Quantity(
        label,
        experiment,
        published,
        decimals,
        lambda m: m[experiment]["wave_speed_ratio"],
        lambda m: _ratio_interval(m[experiment]),
        variants=lambda m: m[experiment].get("wave_speed_ratio_variants") or {},
    )


def _swim(m: Metrics) -> float:
    return float(m["control"]["swim_speed"])


def _slip_interval(m: Metrics) -> tuple[float, float]:
    c = m["control"]
    lo, hi = _ratio_interval(c, c["activation_wave_speed"])
    return c["swim_speed"] / hi, c["swim_speed"] / lo


def _slip_variants(m: Metrics) -> dict[str, float | None]:
    c = m["control"]
    vs = c.get("wave_speed_ratio_variants") or {}
    return {
        k: (c["swim_speed"] / (r * c["activation_wave_speed"]) if r else None)
        for k, r in vs.items()
    }


#: The source's claims P1–P13, laid out as a table (one claim, its quantities and criteria per
#: entry; the marker on its closing line keeps that layout).
CLAIMS: tuple[Claim, ...] = (
    Claim("P1", "control", "ratio 0.78 (the calibration target)",
          (_ratio("control", "ratio", 0.78, 2),), calibration=True),
    Claim("P2", "control", "swimming speed 0.40 BL/s (asymptote); slip 0.51; curvature wave 0.78 BL/s",
          (Quantity("swimming speed", "control", 0.40, 2, _swim, lambda m: (_swim(m), _swim(m)),
                    "BL/s"),
           Quantity("slip", "control", 0.51, 2, lambda m: m["control"]["slip"], _slip_interval,
                    variants=_slip_variants),
           Quantity("curvature wave speed", "control", 0.78, 2,
                    lambda m: m["control"]["curvature_wave_speed"],
                    lambda m: _ratio_interval(m["control"], m["control"]["activation_wave_speed"]),
                    "BL/s"))),
    Claim("P3", "control", "phase lag rises from head to tail; smaller than the lamprey's 0.10 (24 %) "
          "→ 0.23 (76 %) but with a similar gradient",
          (Criterion("lag profile", "lag(76 %) > lag(24 %); lag(24 %) < 0.10 and lag(76 %) < 0.23; "
                     "gradient between 0.5 and 2 times the lamprey's", p3_lag_profile),)),
    Claim("P4", "no_fluid", "a wave-speed difference persists (ratio < 1); the mechanical wave slows "
          "slightly mid-body, then speeds up towards the tail",
          (Criterion("ratio < 1, slowest mid-body", "ratio < 1 under every analysis variant; the "
                     "local curvature-wave speed (passage time of the extrema smoothed by a cubic "
                     "in s) is slowest within 0.25–0.75 l and at least 5 % faster at the tail end", p4_no_fluid),)),
    Claim("P5", "no_taper", "ratio ≈ 1 (taper is necessary for the difference)",
          (_ratio("no_taper", "ratio", 1.0, 1),)),
    Claim("P6", "no_damping", "ratio rises to 0.96 (damping is necessary for the difference)",
          (_ratio("no_damping", "ratio", 0.96, 2),)),
    Claim("P7", "no_lv", "ratio ≈ 1", (_ratio("no_lv", "ratio", 1.0, 1),)),
    Claim("P8", "no_lv_half", "ratio nearly equal to control (≈ 0.78)",
          (_ratio("no_lv_half", "ratio", 0.78, 1),)),
    Claim("P9", "no_length", "ratio 0.79", (_ratio("no_length", "ratio", 0.79, 2),)),
    Claim("P10", "no_velocity", "ratio 0.77; phase lags reduced over the first half of the body, "
          "the lag in the most rostral segment abolished",
          (_ratio("no_velocity", "ratio", 0.77, 2),
           Criterion("rostral lags", "mean lag over s ≤ 0.5 l below the control's; lag at the most "
                     "rostral active joint ≤ 0.01 cycle", p10_rostral_lags))),
    Claim("P11", "freq_2hz", "ratio 0.71", (_ratio("freq_2hz", "ratio", 0.71, 2),)),
    Claim("P12", "stiff", "ratio 0.9", (_ratio("stiff", "ratio", 0.9, 1),)),
    Claim("P13", "turn", "a steady turn",
          (Criterion("steady turn", "steady swimming whose heading changes by ≥ 1° per cycle, by the "
                     "same amount (spread ≤ 10 % of the mean) in each of the last three cycles", p13_steady_turn),)),
)  # fmt: skip

#: Experiments the claims need (besides the control).
CLAIM_EXPERIMENTS: tuple[str, ...] = tuple(dict.fromkeys(c.experiment for c in CLAIMS))


def evaluate_claims(metrics: Metrics) -> list[dict[str, Any]]:
    """Every claim's record (see :meth:`Claim.evaluate`), in the order P1–P13."""
    return [c.evaluate(metrics) for c in CLAIMS]


#: The claims that are predictions (P2–P13): every claim but the calibration target.
PREDICTIONS: tuple[str, ...] = tuple(c.id for c in CLAIMS if not c.calibration)


def count_reproduced(records: list[dict[str, Any]]) -> int:
    """Predictions whose verdict is "reproduced" or "qualitative: holds" (P1, the calibration
    target, has the verdict "calibrated" and is never counted)."""
    return sum(r["verdict"] in ("reproduced", "qualitative: holds") for r in records)


def count_calibrated(records: list[dict[str, Any]]) -> int:
    """Calibration targets met (verdict "calibrated")."""
    return sum(r["verdict"] == "calibrated" for r in records)


def headline(records: list[dict[str, Any]]) -> str:
    """The headline: "k of 12 predictions reproduced by the source's analysis; m more within
    the analysis uncertainty; n not reproduced" (:mod:`.verdicts`)."""
    return _headline(records, PREDICTIONS)


def claim_counts(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The counts of paper.json: predictions (P2–P13); ``claims_reproduced``, those whose verdict
    is "reproduced" under the analysis interval (= reproduced by the source's analysis + within
    the analysis uncertainty); the strict counts and the headline; the calibration targets (P1)
    and those met."""
    c = strict_counts(records, PREDICTIONS)
    return {
        "predictions": len(PREDICTIONS),
        "headline": headline(records),
        "reproduced_by_source_analysis": c["reproduced"],
        "within_analysis_uncertainty": c["within analysis uncertainty"],
        "not_reproduced": c["not reproduced"],
        "not_run": c["not run"],
        "claims_reproduced": count_reproduced(records),
        "calibration_targets": [r["id"] for r in records if r["id"] not in PREDICTIONS],
        "claims_calibrated": count_calibrated(records),
    }


def ratio_distance(metrics: Metrics) -> float:
    """Root-mean-square distance of the model's ratios (default analysis) to the published ones,
    over the claims that publish a ratio (P1, P5–P9, P11, P12, and P10's ratio)."""
    d = []
    for c in CLAIMS:
        for p in c.parts:
            if isinstance(p, Quantity) and p.label == "ratio" and p.experiment in metrics:
                v = metrics[p.experiment].get("wave_speed_ratio")
                d.append((v - p.published) ** 2 if v is not None else 1.0)
    return math.sqrt(sum(d) / len(d)) if d else math.nan
