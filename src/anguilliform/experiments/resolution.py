"""Resolution as a source of uncertainty: every claim at N = 21 (the source's links) and at N = 84.

The source says the discrete model approaches the continuous rod for N = O(100). At N = 84 the
package's one calibration (:func:`anguilliform.experiments.calibrate.calibrate`, spec §7) is
repeated: c_ζ is root-found so that the N = 84 control ratio is 0.78, and every experiment the
claims need is run at N = 84 with that c_ζ. The calibration is cached in
``DIR/runs/calibration_N84.json`` (reused while the N = 84 control configuration and the package
version are unchanged); the runs are ordinary reproduction runs (``DIR/runs/resolution_N84_*.nc``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .._io import write_text_atomic
from .._version import __version__, config_hash
from ..config import load_config
from .claims import CLAIM_EXPERIMENTS, PREDICTIONS, headline
from .runs import RunSpec

__all__ = [
    "FINE_N",
    "PREFIX",
    "attach_resolution",
    "calibrated_gain",
    "fine_metrics",
    "resolution_runs",
]

#: The finer chain (links) the claims are re-evaluated at.
FINE_N = 84
#: Run-name prefix of the N = 84 runs.
PREFIX = f"resolution_N{FINE_N}_"


def _cache_key() -> str:
    cfg = load_config("control", {"simulation.n_links": FINE_N})
    return config_hash(cfg.to_toml())


def calibrated_gain(runs_dir: Path, log: Any = None) -> dict[str, Any]:
    """The N = 84 calibration ``{"curvature_gain", "evaluations", "ratio", ...}``, from the cache
    or computed (the package's calibration, a few N = 84 control runs, sequential)."""
    from .calibrate import calibrate

    path = runs_dir / f"calibration_N{FINE_N}.json"
    key = _cache_key()
    if path.exists():
        try:
            doc = json.loads(path.read_text())
            if doc.get("config_hash") == key and doc.get("anguilliform_version") == __version__:
                return dict(doc)
        except (OSError, ValueError):
            pass
    g0 = load_config("control").muscle.curvature_gain
    if log is not None:
        log(f"calibrating c_zeta at N = {FINE_N} (the package's calibration) ...")
    over = {"simulation.n_links": FINE_N}
    try:  # a bracket around the N = 21 value first (fewer runs), then calibrate's default
        res = calibrate("control", overrides=over, bracket=(0.6 * g0, 1.3 * g0))
    except ValueError:
        res = calibrate("control", overrides=over)
    doc = {
        "anguilliform_version": __version__,
        "config_hash": key,
        "n_links": FINE_N,
        "curvature_gain": float(res.curvature_gain),
        "curvature_gain_N21": float(g0),
        "ratio": float(res.metrics["wave_speed_ratio"]),
        "evaluations": [[float(g), float(r)] for g, r in res.evaluations],
    }
    runs_dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json.dumps(doc, indent=1))
    return doc


def resolution_runs(gain: float) -> list[RunSpec]:
    """Every experiment the claims need, at N = 84 with the N = 84 calibration's c_ζ."""
    over = {"simulation.n_links": FINE_N, "muscle.curvature_gain": round(gain, 6)}
    return [
        RunSpec(f"{PREFIX}{e}", e, dict(over), "resolution", f"{e}, N = {FINE_N}")
        for e in CLAIM_EXPERIMENTS
    ]


def fine_metrics(metrics: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The N = 84 runs' metrics under their experiment names (what the claims read)."""
    return {k.removeprefix(PREFIX): v for k, v in metrics.items() if k.startswith(PREFIX)}


def _values(record: dict[str, Any]) -> dict[str, float | None]:
    return {
        p["label"]: p.get("value") for p in record.get("parts", []) if p["kind"] == "quantitative"
    }


def attach_resolution(
    records: list[dict[str, Any]],
    fine: list[dict[str, Any]] | None,
    computed: bool,
    reason: str = "",
    calibration: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Give every claim's record its ``resolution``: ``{"N21": {values, strict_verdict}, "N84":
    {values, strict_verdict} | None, "changes_with_N": bool | None}`` (None: not computed, with
    the reason in paper.json's ``resolution``). Returns paper.json's top-level ``resolution``.

    ``fine``: the claims' records at N = 84 (:func:`anguilliform.experiments.claims.evaluate_claims`
    on :func:`fine_metrics`), in the order of ``records``."""
    by_id = {r["id"]: r for r in fine or []} if computed else {}
    for r in records:
        f = by_id.get(r["id"])
        coarse = {"values": _values(r), "strict_verdict": r["strict_verdict"]}
        if f is None:
            r["resolution"] = {"N21": coarse, "N84": None, "changes_with_N": None}
            continue
        r["resolution"] = {
            "N21": coarse,
            "N84": {"values": _values(f), "strict_verdict": f["strict_verdict"]},
            "changes_with_N": f["strict_verdict"] != r["strict_verdict"],
        }
    top: dict[str, Any] = {"computed": bool(computed and fine), "reason": reason}
    top["n_links"] = [21, FINE_N]
    if computed and fine:
        top.update(
            curvature_gain={
                "N21": calibration["curvature_gain_N21"],
                "N84": calibration["curvature_gain"],
            }
            if calibration
            else None,
            calibration_evaluations=(calibration or {}).get("evaluations"),
            headline_N84=headline(fine),
            verdicts_changing_with_N=[
                r["id"]
                for r in records
                if r["id"] in PREDICTIONS and r["resolution"]["changes_with_N"]
            ],
        )
    return top
