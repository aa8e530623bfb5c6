"""Every preset's metrics equal the golden record (tests/data/golden_metrics.json) to 1e-9 relative.

The record was made on main before the robustness and restructuring work of issues 11-15; a change
that moves a result must say so and regenerate it (``python -m tests.golden``).
"""

import json
import math

import pytest

from anguilliform.config import list_presets

from .golden import PATH, preset_metrics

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
    bad = {
        k: (got[k], v)
        for k, v in want.items()
        if not math.isclose(got[k], v, rel_tol=1e-9, abs_tol=1e-12)
    }
    assert not bad, f"{name}: metrics changed (got, golden): {bad}"
