"""The strict verdicts of the source's claims and the headline counts.

A claim's record (:meth:`anguilliform.experiments.claims.Claim.evaluate`) holds each part's
``passed`` (within the tolerance of the model's interval over the analysis variants) and, for a
number, ``passed_default`` (within it under the default analysis, the source's: spline of the
joint angles, extrema of curvature, linear regression of their passage). The strict verdict is

- ``reproduced``: every part holds, every number under the default analysis;
- ``within analysis uncertainty``: every part holds, some number only under other analysis
  variants (:func:`variants_reaching` names them, the record's ``analysis_spread`` gives the
  spread);
- ``not reproduced``: some part misses under every variant.

The calibration target (P1) keeps ``calibrated`` / ``calibration missed`` and is counted in none.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["STRICT_VERDICTS", "headline", "strict_counts", "strict_verdict", "variants_reaching"]

#: The three verdicts the headline counts (predictions only).
STRICT_VERDICTS = ("reproduced", "within analysis uncertainty", "not reproduced")


def strict_counts(records: list[dict[str, Any]], predictions: Sequence[str]) -> dict[str, int]:
    """Records of ``predictions`` (the ids P2–P13) per strict verdict, and those not run; a calibration target is never
    counted, whatever its record says."""
    pred = [r for r in records if r["id"] in predictions]
    out = {v: sum(strict_verdict(r) == v for r in pred) for v in STRICT_VERDICTS}
    out["not run"] = sum(strict_verdict(r) == "not run" for r in pred)
    return out


def headline(records: list[dict[str, Any]], predictions: Sequence[str]) -> str:
    """ "k of 12 predictions reproduced by the source's analysis; m more within the analysis
    uncertainty; n not reproduced" (and how many were not run, if any)."""
    c = strict_counts(records, predictions)
    text = (
        f"{c['reproduced']} of {len(predictions)} predictions reproduced by the source's "
        f"analysis; {c['within analysis uncertainty']} more within the analysis uncertainty; "
        f"{c['not reproduced']} not reproduced"
    )
    return text + (f"; {c['not run']} not run" if c["not run"] else "")


def strict_verdict(record: Mapping[str, Any]) -> str:
    """The strict verdict of a claim's record (see the module doc): ``reproduced``, ``within
    analysis uncertainty`` or ``not reproduced``; ``calibrated``, ``calibration missed`` and ``not
    run`` pass through. Built from the parts' ``passed`` (interval) and ``passed_default``."""
    if record["verdict"] in ("calibrated", "calibration missed", "not run"):
        return str(record["verdict"])
    parts = record["parts"]
    if not parts or not all(p["passed"] for p in parts):
        return "not reproduced"
    if all(p.get("passed_default", False) for p in parts if p["kind"] == "quantitative"):
        return "reproduced"
    return "within analysis uncertainty"


def variants_reaching(quant: list[dict[str, Any]]) -> list[str]:
    """Analysis variants under which every part that misses by default is within the tolerance
    (their intersection; the union when no single variant reaches them all)."""
    missing = [p for p in quant if not p.get("passed_default", False) and "variants_within" in p]
    if not missing:
        return []
    sets = [set(p["variants_within"]) for p in missing]
    both = set.intersection(*sets)
    return sorted(both or set.union(*sets))
