"""Strict verdicts, the headline counts, the N = 84 column and the "what would it take" table,
built from synthetic metrics (no simulation)."""

import json
import math

import numpy as np
import pytest

from anguilliform.experiments.claims import PREDICTIONS, claim_counts, evaluate_claims, headline
from anguilliform.experiments.paper import write_paper_json
from anguilliform.experiments.resolution import attach_resolution
from anguilliform.experiments.verdicts import strict_counts, strict_verdict
from anguilliform.experiments.what_it_takes import change_points, takes_table
from anguilliform.experiments.what_it_takes_report import markdown

from .test_claims import fake_metrics


def one_of_each():
    """P6 reproduced by the default analysis, P11 only under the `harmonic` variant, P12 under
    none (every other ratio at its published value)."""
    m = fake_metrics(
        no_taper=1.0, no_lv=1.0, no_lv_half=0.78, no_length=0.79, no_velocity=0.77, stiff=0.9
    )
    m["no_damping"]["wave_speed_ratio"] = 0.95
    m["no_damping"]["wave_speed_ratio_variants"] = {"default": 0.95, "harmonic": 0.93}
    m["freq_2hz"]["wave_speed_ratio"] = 0.66
    m["freq_2hz"]["wave_speed_ratio_variants"] = {"default": 0.66, "harmonic": 0.70, "x": 0.60}
    m["stiff"]["wave_speed_ratio"] = 1.12
    m["stiff"]["wave_speed_ratio_variants"] = {"default": 1.12, "harmonic": 1.10}
    return m


def by_id(records):
    return {r["id"]: r for r in records}


def test_one_verdict_of_each_kind():
    recs = by_id(evaluate_claims(one_of_each()))
    assert recs["P6"]["strict_verdict"] == "reproduced"
    p11 = recs["P11"]
    assert p11["strict_verdict"] == "within analysis uncertainty"
    assert p11["verdict"] == "reproduced"  # the older key keeps its meaning: the interval
    assert p11["variants_reaching"] == ["harmonic"]
    assert p11["analysis_spread"]["ratio"] == pytest.approx(0.70 - 0.60)
    assert recs["P12"]["strict_verdict"] == "not reproduced"
    assert recs["P1"]["strict_verdict"] == "calibrated"
    # the qualitative claims: a criterion that holds is reproduced, one that fails is not
    assert recs["P3"]["strict_verdict"] == "reproduced"
    m = one_of_each()
    m["control"]["phase_lag_76"] = 0.0
    assert by_id(evaluate_claims(m))["P3"]["strict_verdict"] == "not reproduced"


def test_headline_counts_the_twelve_predictions():
    recs = evaluate_claims(one_of_each())
    c = claim_counts(recs)
    # P2 slip 0.40/0.78 = 0.513 and P13 hold: 12 - P11 - P12 = 10 reproduced
    assert (c["reproduced_by_source_analysis"], c["within_analysis_uncertainty"]) == (10, 1)
    assert c["not_reproduced"] == 1 and c["not_run"] == 0
    assert c["headline"] == (
        "10 of 12 predictions reproduced by the source's analysis; 1 more within the analysis "
        "uncertainty; 1 not reproduced"
    )
    assert c["claims_reproduced"] == 11  # the older count: reproduced + within the uncertainty


def test_p1_is_never_counted():
    recs = evaluate_claims(one_of_each())
    assert sum(strict_counts(recs, PREDICTIONS).values()) == len(PREDICTIONS) == 12
    # even a P1 record that claims "reproduced" counts in none of the three
    forged = [
        {**r, "verdict": "reproduced", "strict_verdict": "reproduced"} if r["id"] == "P1" else r
        for r in recs
    ]
    assert strict_counts(forged, PREDICTIONS) == strict_counts(recs, PREDICTIONS)
    assert headline(forged) == headline(recs)
    assert "P1" not in PREDICTIONS


def test_strict_verdict_of_a_missing_run_and_a_failed_part():
    m = one_of_each()
    del m["stiff"]
    recs = by_id(evaluate_claims(m))
    assert recs["P12"]["strict_verdict"] == "not run"
    assert "1 not run" in headline(list(recs.values()))
    rec = {"verdict": "reproduced", "parts": [{"kind": "quantitative", "passed": False}]}
    assert strict_verdict(rec) == "not reproduced"


def test_resolution_column_flags_a_verdict_that_changes_with_n():
    coarse = evaluate_claims(one_of_each())
    m = one_of_each()
    m["stiff"]["wave_speed_ratio"] = 0.92
    m["stiff"]["wave_speed_ratio_variants"] = {"default": 0.92}
    top = attach_resolution(coarse, evaluate_claims(m), True, calibration=None)
    recs = by_id(coarse)
    assert recs["P12"]["resolution"]["changes_with_N"] is True
    assert recs["P12"]["resolution"]["N84"]["values"]["ratio"] == pytest.approx(0.92)
    assert recs["P12"]["resolution"]["N21"]["values"]["ratio"] == pytest.approx(1.12)
    assert recs["P6"]["resolution"]["changes_with_N"] is False
    assert top["verdicts_changing_with_N"] == ["P12"]
    assert top["headline_N84"].startswith("11 of 12")
    skipped = evaluate_claims(one_of_each())
    top = attach_resolution(skipped, None, False, "skipped in --quick (smoke mode)")
    assert top["computed"] is False and "quick" in top["reason"]
    assert all(r["resolution"]["N84"] is None for r in skipped)


def test_paper_json_keeps_the_old_keys_and_adds_the_strict_ones(tmp_path):
    info = {"computed": True, "reason": "", "calibration": None}
    write_paper_json(tmp_path, one_of_each(), fine=one_of_each(), resolution=info)
    doc = json.loads((tmp_path / "paper.json").read_text())
    for k in ("predictions", "claims_reproduced", "calibration_targets", "claims_calibrated"):
        assert k in doc, k
    assert doc["headline"].startswith("10 of 12 predictions reproduced by the source's analysis")
    assert doc["resolution"]["computed"] and doc["resolution"]["verdicts_changing_with_N"] == []
    p11 = by_id(doc["claims"])["P11"]
    assert p11["verdict"] == "reproduced" and p11["strict_verdict"].startswith("within")
    assert info["headline_N84"] == doc["resolution"]["headline_N84"]


def _row(i, metrics, gain=16.5):
    return {
        "point": {"reading.id": float(i)},
        "status": "ok",
        "metrics": {"curvature_gain": gain},
        "records": evaluate_claims(metrics),
    }


def test_what_would_it_take_measures_each_change_against_the_defaults():
    base = one_of_each()
    better = one_of_each()  # reaches P12, loses P6, moves P11 away
    better["stiff"]["wave_speed_ratio"] = 0.91
    better["stiff"]["wave_speed_ratio_variants"] = {"default": 0.91}
    better["no_damping"]["wave_speed_ratio"] = 0.80
    better["no_damping"]["wave_speed_ratio_variants"] = {"default": 0.80}
    better["freq_2hz"]["wave_speed_ratio"] = 0.55
    better["freq_2hz"]["wave_speed_ratio_variants"] = {"default": 0.55}
    tab = takes_table([_row(0, base), _row(1, better, 40.0)])
    assert set(tab["targets"]) == {"P11", "P12"}  # not reproduced by the default analysis
    ch = tab["changes"][1]
    assert ch["gained"] == ["P12"] and ch["lost"] == ["P6"]
    assert ch["further"] == ["P6", "P11"]  # 0.95 -> 0.80 of 0.96, 0.66 -> 0.55 of 0.71
    assert ch["cells"]["P12"]["within"] and ch["cells"]["P12"]["distance"] == pytest.approx(
        (0.91 - 0.9) / 0.065
    )
    assert tab["targets"]["P12"][0] == {
        "change": ch["label"],
        "distance": pytest.approx(0.01 / 0.065),
        "reached": "reproduced",
    }
    # P11 further (0.66 -> 0.55), P12 closer (1.12 -> 0.91): they pull against each other
    assert {"claims": ["P11", "P12"], "against": [ch["label"]], "together": []} in tab["conflicts"]
    assert all(c["status"] == "not run" for c in tab["changes"][2:])
    text = markdown(tab)
    assert "| **P11 vs P12** | 1: " in text and "| *published* |" in text
    assert math.isnan(tab["reference"]["cells"]["P3"]["distance"])  # a criterion: no distance


def test_what_would_it_take_changes_are_one_parameter_or_readings():
    pts = change_points()
    assert pts[0][:2] == ("defaults", "reference") and pts[0][2] == {"reading.id": 0.0}
    assert len({p["reading.id"] for _, _, p in pts}) == len(pts)
    for label, kind, p in pts:
        axes = [k for k in p if k != "reading.id"]
        if kind in ("§10 reading", "one parameter"):
            assert len(axes) == 1, label
        assert not any("curvature_gain" in k for k in p), label  # every change recalibrated


def test_what_would_it_take_figure_draws_every_cell():
    from anguilliform.viz.what_it_takes import plot_what_it_takes

    dist = np.array([[0.5, np.nan], [-8.0, 2.0]])
    fig = plot_what_it_takes(
        ["a", "b"], ["P1", "P2"], dist, [["x", "holds"], ["y", "z"]], np.abs(dist) <= 1
    )
    img = fig.axes[0].images[0].get_array()
    assert img.mask.tolist() == [[False, True], [False, False]]
    assert img[1, 0] == -6.0  # clipped to the colour scale


def test_readme_paragraph_is_written_from_paper_json(tmp_path):
    from anguilliform.experiments.paper_claims import results_paragraph

    write_paper_json(tmp_path, one_of_each())
    doc = json.loads((tmp_path / "paper.json").read_text())
    text = results_paragraph(doc)
    assert doc["headline"] in text
    assert "P11 (`freq_2hz`, ratio 0.660 vs 0.71: `harmonic`)" in text
    assert "Not reproduced: P12 (`stiff`, ratio 1.120 vs 0.9)" in text
    assert "N = 84: not computed" in text


def test_reproduction_report_section_reads_the_what_would_it_take_table(tmp_path):
    from anguilliform.experiments.report import Report
    from anguilliform.experiments.what_it_takes_report import takes_section

    doc = Report()
    takes_section(doc, tmp_path)
    assert "Not measured here" in "\n".join(doc.blocks)
    base, other = one_of_each(), one_of_each()
    other["stiff"]["wave_speed_ratio_variants"] = {"default": 0.91}
    other["stiff"]["wave_speed_ratio"] = 0.91
    other["freq_2hz"]["wave_speed_ratio_variants"] = {"default": 0.55}
    other["freq_2hz"]["wave_speed_ratio"] = 0.55
    tab = takes_table([_row(0, base), _row(1, other, 40.0)])
    (tmp_path / "what-would-it-take").mkdir()
    (tmp_path / "what-would-it-take" / "what_would_it_take.json").write_text(
        json.dumps({"anguilliform_version": "x", **tab}, default=float)
    )
    doc = Report()
    takes_section(doc, tmp_path)
    text = "\n".join(doc.blocks)
    assert "- **P12** (" in text and "P11 vs P12 (1 apart, 0 together)" in text
