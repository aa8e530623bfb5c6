"""The source's claims P1-P13: tolerance, verdicts, paper.json."""

import json

import pytest

from anguilliform.experiments.claims import (
    CLAIMS,
    RESOLUTION,
    count_reproduced,
    evaluate_claims,
    part_reproduced,
    tolerance,
)
from anguilliform.experiments.paper import write_paper_json


def fake_metrics(**ratios):
    """Metrics of every experiment the claims need, with the given ratios (others 0.78)."""
    names = {c.experiment for c in CLAIMS}
    out = {}
    for n in names:
        r = ratios.get(n, 0.78)
        out[n] = {
            "wave_speed_ratio": r,
            "wave_speed_ratio_variants": {"default": r, "harmonic": r - 0.01},
            "wave_speed_ratio_min": r - 0.01,
            "wave_speed_ratio_max": r,
            "activation_wave_speed": 1.0,
            "curvature_wave_speed": r,
            "swim_speed": 0.40,
            "slip": 0.40 / r,
            "phase_lag_24": 0.05,
            "phase_lag_76": 0.20,
            "phase_lag_rostral": 0.0,
            "phase_lag_front_mean": 0.02,
            "curvature_wave_local_min_position": 0.5,
            "curvature_wave_tail_slowness": 0.5,
            "heading_drift": 0.1,
            "heading_drift_spread": 0.02,
            "turning_radius": 2.0,
        }
    out["control"]["slip"] = 0.51
    out["no_velocity"]["phase_lag_front_mean"] = 0.0
    return out


def test_tolerance_rule():
    assert tolerance(2) == pytest.approx(0.005 + RESOLUTION)
    assert tolerance(1) == pytest.approx(0.05 + RESOLUTION)


def test_part_verdict_flips_at_the_tolerance():
    tol = tolerance(2)
    assert part_reproduced((0.96 - tol + 1e-6,) * 2, 0.96, tol)
    assert not part_reproduced((0.96 - tol - 1e-6,) * 2, 0.96, tol)
    # the analysis interval counts: a default value outside, a variant inside
    assert part_reproduced((0.90, 0.95), 0.96, tol)
    assert not part_reproduced((0.90, 0.93), 0.96, tol)


@pytest.mark.parametrize("delta,verdict", [(0.019, "reproduced"), (0.021, "not reproduced")])
def test_claim_verdict_flips_when_the_value_crosses_the_tolerance(delta, verdict):
    m = fake_metrics(no_damping=0.96 - delta)
    # a variant range collapsed onto the value, so only the value decides
    m["no_damping"]["wave_speed_ratio_variants"] = {"default": 0.96 - delta}
    p6 = next(r for r in evaluate_claims(m) if r["id"] == "P6")
    assert p6["verdict"] == verdict
    assert p6["difference"] == pytest.approx(-delta)


def test_reproduced_only_within_the_analysis_uncertainty_is_marked():
    m = fake_metrics(no_damping=0.90)
    m["no_damping"]["wave_speed_ratio_variants"] = {"default": 0.90, "harmonic": 0.95}
    p6 = next(r for r in evaluate_claims(m) if r["id"] == "P6")
    assert p6["verdict"] == "reproduced"
    assert "harmonic" in p6["note"]


def test_qualitative_claims_have_criteria_and_can_fail():
    m = fake_metrics()
    recs = {r["id"]: r for r in evaluate_claims(m)}
    assert recs["P3"]["verdict"] == "qualitative: holds" and recs["P3"]["criterion"]
    m["control"]["phase_lag_76"] = 0.0  # lag no longer rises head -> tail
    m["turn"]["heading_drift_spread"] = 0.5  # not a steady turn
    recs = {r["id"]: r for r in evaluate_claims(m)}
    assert recs["P3"]["verdict"] == "qualitative: fails"
    assert recs["P13"]["verdict"] == "qualitative: fails"


def test_missing_run_is_not_run():
    m = fake_metrics()
    del m["stiff"]
    p12 = next(r for r in evaluate_claims(m) if r["id"] == "P12")
    assert p12["verdict"] == "not run"


def test_paper_json_has_thirteen_claims_with_fields(tmp_path):
    records = write_paper_json(
        tmp_path,
        fake_metrics(
            no_taper=1.0,
            no_lv=1.0,
            stiff=0.9,
            no_damping=0.96,
            freq_2hz=0.71,
            no_length=0.79,
            no_velocity=0.77,
        ),
    )
    doc = json.loads((tmp_path / "paper.json").read_text())
    assert [c["id"] for c in doc["claims"]] == [f"P{i}" for i in range(1, 14)]
    for c in doc["claims"]:
        for key in (
            "experiment",
            "claim",
            "value",
            "published",
            "difference",
            "uncertainty",
            "tolerance",
            "verdict",
            "criterion",
            "parts",
        ):
            assert key in c, (c["id"], key)
        assert c["verdict"] in (
            "reproduced",
            "not reproduced",
            "qualitative: holds",
            "qualitative: fails",
            "calibrated",
        )
    # P1 is the calibration target: its own verdict, outside the counts of predictions
    assert doc["claims_reproduced"] == count_reproduced(records) == 12
    assert doc["predictions"] == 12 and doc["claims_calibrated"] == 1
    assert doc["calibration_targets"] == ["P1"]
    assert next(iter(doc)) == "mode" and doc["mode"] == "full"
    p1 = doc["claims"][0]
    assert p1["verdict"] == "calibrated"
    assert p1["published"] == 0.78 and p1["uncertainty"] == {"min": 0.77, "max": 0.78}


def test_quick_paper_json_says_quick_and_p1_is_calibrated_not_counted(tmp_path):
    from anguilliform import load_config
    from anguilliform._version import __version__, config_hash

    cfg = load_config("control")
    write_paper_json(tmp_path, fake_metrics(), quick=True, config=cfg)
    doc = json.loads((tmp_path / "paper.json").read_text())
    assert list(doc)[:4] == ["mode", "anguilliform_version", "config_hash", "lock_hash"]
    assert doc["mode"] == "quick" and doc["anguilliform_version"] == __version__
    assert doc["config_hash"] == config_hash(cfg.to_toml())
    recs = {r["id"]: r for r in doc["claims"]}
    assert recs["P1"]["verdict"] == "calibrated"
    assert doc["claims_reproduced"] == sum(
        recs[i]["verdict"] in ("reproduced", "qualitative: holds") for i in recs if i != "P1"
    )
    # a missed calibration target is said so, and still not counted as a prediction
    write_paper_json(tmp_path, fake_metrics(control=0.70), quick=True)
    doc = json.loads((tmp_path / "paper.json").read_text())
    assert doc["claims"][0]["verdict"] == "calibration missed" and doc["claims_calibrated"] == 0
    assert doc["config_hash"] is None
