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


def record() -> dict[str, dict[str, float]]:
    return {name: preset_metrics(name) for name in list_presets()}


if __name__ == "__main__":
    PATH.write_text(json.dumps(record(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {PATH}")
