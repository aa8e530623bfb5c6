"""anguilliform: the neuromechanical swimmer of McMillen, Williams & Holmes (2008).

Public API (everything else is private; docs/api.md)::

    import anguilliform as ag

    cfg = ag.load_config("control").replace("body.damping", 25.0)   # validated
    res = ag.simulate(cfg)
    res.metrics()["wave_speed_ratio"]; res.dataset; res.plot.waves()
    ds = ag.sweep.run({...}, "DIR")     # a gridded xarray.Dataset; ag.sweep.open("DIR")

The names are imported on first use (PEP 562 ``__getattr__``): ``import anguilliform`` and the
command line's ``--version`` and ``--help`` import neither numba, xarray, scipy nor matplotlib.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from . import sweep
    from ._version import __version__
    from .analysis.kinematics import KINEMATICS_UNITS, analyse_midline
    from .analysis.metrics import METRIC_UNITS
    from .analysis.midline import (
        MidlineTable,
        midline_table,
        model_midline,
        read_midline,
        write_midline,
    )
    from .config import Config, ConfigError, list_presets, load_config
    from .driver import Result, SimulationError, SimulationInterrupted, open_result, simulate
    from .experiments.claims import CLAIMS, evaluate_claims
    from .model.muscle import MuscleParameters, muscle_parameters
    from .model.swimmer import Swimmer, state_labels
    from .viz.accessor import ResultPlot

#: Each public name and the module it is imported from on first use. A new public name: its
#: module here, its import under TYPE_CHECKING above (for type checkers), its name in __all__.
_LAZY = {
    "__version__": "._version",
    "Config": ".config",
    "ConfigError": ".config",
    "list_presets": ".config",
    "load_config": ".config",
    "Result": ".driver",
    "SimulationError": ".driver",
    "SimulationInterrupted": ".driver",
    "open_result": ".driver",
    "simulate": ".driver",
    "ResultPlot": ".viz.accessor",
    "METRIC_UNITS": ".analysis.metrics",
    "MuscleParameters": ".model.muscle",
    "muscle_parameters": ".model.muscle",
    "Swimmer": ".model.swimmer",
    "state_labels": ".model.swimmer",
    "CLAIMS": ".experiments.claims",
    "evaluate_claims": ".experiments.claims",
    "MidlineTable": ".analysis.midline",
    "midline_table": ".analysis.midline",
    "model_midline": ".analysis.midline",
    "read_midline": ".analysis.midline",
    "write_midline": ".analysis.midline",
    "analyse_midline": ".analysis.kinematics",
    "KINEMATICS_UNITS": ".analysis.kinematics",
}
#: Modules imported along with a module of ``_LAZY`` for what they register: the figures of
#: ``Result.plot`` (the driver's results, drawn by the layer above it).
_ALONG = {".driver": ".viz.accessor"}

__all__ = [
    "CLAIMS",
    "KINEMATICS_UNITS",
    "METRIC_UNITS",
    "Config",
    "ConfigError",
    "MidlineTable",
    "MuscleParameters",
    "Result",
    "ResultPlot",
    "SimulationError",
    "SimulationInterrupted",
    "Swimmer",
    "__version__",
    "analyse_midline",
    "evaluate_claims",
    "list_presets",
    "load_config",
    "midline_table",
    "model_midline",
    "muscle_parameters",
    "open_result",
    "read_midline",
    "simulate",
    "state_labels",
    "sweep",
    "write_midline",
]


def __getattr__(name: str) -> Any:
    """A public name imported from its module on first use (then cached in the package), or a
    subpackage (``anguilliform.sweep``) imported on attribute access."""
    if name in _LAZY:
        module = _LAZY[name]
        value = getattr(importlib.import_module(module, __name__), name)
        if module in _ALONG:
            importlib.import_module(_ALONG[module], __name__)
    elif not name.startswith("__"):
        try:
            value = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":  # the submodule exists; one of its imports not
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
