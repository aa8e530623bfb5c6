"""Every metric the package computes has a unit (the metrics table, ``--json`` and the files)."""

import pytest

from anguilliform import load_config, simulate
from anguilliform.analysis.metrics import METRIC_UNITS


@pytest.mark.parametrize("name", ["control", "prescribed", "cpg_feedback"])
def test_every_metric_has_a_unit(name):
    cfg = load_config(name, {"simulation.stop": "t_end", "simulation.t_end": 3.0})
    metrics = simulate(cfg).metrics()
    missing = sorted(set(metrics) - set(METRIC_UNITS))
    assert not missing, f"metrics without a unit in analysis.METRIC_UNITS: {missing}"
