"""Every preset's metrics equal the golden record (tests/data/golden_metrics.json) within what its
solver tolerance allows, and no more: the derivation of each metric's tolerance is in
:mod:`tests.golden`. A change that moves a result must say so and regenerate the record
(``python -m tests.golden``)."""

import json

import pytest

from anguilliform.config import list_presets, load_config

from .golden import PATH, allowed_multiple, differences, preset_metrics

GOLDEN = json.loads(PATH.read_text())


def test_golden_covers_every_preset():
    assert set(GOLDEN) <= set(list_presets())
    assert {"control", "prescribed", "cpg_feedback", "stiff"} <= set(GOLDEN)


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_preset_metrics_unchanged(name):
    got = preset_metrics(name)
    want = GOLDEN[name]
    missing = set(want) - set(got)
    assert not missing, f"{name}: metrics no longer computed: {sorted(missing)}"
    bad = differences(got, want, allowed_multiple(name, want))
    assert not bad, f"{name}: metrics changed (got, golden, allowed): {bad}"


def test_comparison_catches_a_real_change():
    """The calibration c_ζ perturbed by 1e-4 relative (a change far below any printed digit) is
    seen: the comparison is not so loose that it passes anything."""
    cfg = load_config("control")
    c_zeta = cfg.muscle.curvature_gain * (1 + 1e-4)
    got = preset_metrics("control", {"muscle.curvature_gain": c_zeta})
    bad = differences(got, GOLDEN["control"], allowed_multiple("control", GOLDEN["control"]))
    assert {"tail_amplitude", "work_net", "work_positive"} <= set(bad), bad


def test_comparison_holds_at_rounding_level():
    """A rounding-level perturbation (c_ζ by 1e-12 relative: the step sequence may change, the
    physics does not) passes, so the test fails on a real change only."""
    cfg = load_config("control")
    c_zeta = cfg.muscle.curvature_gain * (1 + 1e-12)
    got = preset_metrics("control", {"muscle.curvature_gain": c_zeta})
    assert not differences(got, GOLDEN["control"], allowed_multiple("control", GOLDEN["control"]))
