"""Golden metrics of every shipped preset: recorded once, held by ``test_golden.py``.

Regenerate only when a change of results is intended (and say so in the commit):
``python -m tests.golden``. Every preset runs with its own configuration and the solver it selects.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from anguilliform import load_config, simulate
from anguilliform.config import list_presets

PATH = Path(__file__).parent / "data" / "golden_metrics.json"
VOLATILE = {"wall_time_s"}  # measured, not computed


def preset_metrics(name: str) -> dict[str, float]:
    """The scalar, finite metrics of one preset's run."""
    metrics = simulate(load_config(name)).metrics()
    return {
        k: float(v)
        for k, v in metrics.items()
        if isinstance(v, int | float)
        and not isinstance(v, bool)
        and math.isfinite(v)
        and k not in VOLATILE
    }


def assert_within_solver_tolerance(name: str, got: dict) -> None:
    """``got`` (the metrics of preset ``name`` by another method at rtol 1e-6) against the golden
    record (dopri5 at rtol 1e-6). Both keep each step's error below rtol; the global error of a
    5-20 s run is ~50 rtol (rosw, order 3), so the metrics agree to 1e-4 relative (1e-7 absolute for
    quantities that vanish). The heading drift of a straight swimmer (1e-4..1e-3 rad) is a
    difference of O(1) headings: absolute 1e-5 rad; the turning radius (path / drift) is checked
    through its curvature 1/R with the same absolute error on the drift."""
    want = json.loads(PATH.read_text())[name]
    drift = {"heading_drift", "turning_radius"}
    bad = {k: (got[k], v) for k, v in want.items() if k not in drift
           and not math.isclose(got[k], v, rel_tol=1e-4, abs_tol=1e-7)}  # fmt: skip
    assert not bad
    assert abs(got["heading_drift"] - want["heading_drift"]) < 1e-5
    per_rad = 1 / (want["turning_radius"] * want["heading_drift"])
    assert abs(1 / got["turning_radius"] - 1 / want["turning_radius"]) < 1e-5 * abs(per_rad)


def record() -> dict[str, dict[str, float]]:
    return {name: preset_metrics(name) for name in list_presets()}


if __name__ == "__main__":
    PATH.write_text(json.dumps(record(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {PATH}")
