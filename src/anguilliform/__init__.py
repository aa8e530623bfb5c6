"""anguilliform: the neuromechanical swimmer of McMillen, Williams & Holmes (2008).

Public API (everything else is private)::

    from anguilliform import load_config, simulate, open_result

The names are imported on first use (PEP 562 ``__getattr__``): ``import anguilliform`` and the
command line's ``--version`` and ``--help`` import neither numba, xarray, scipy nor matplotlib.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ._version import __version__
    from .config import Config, ConfigError, list_presets, load_config
    from .driver import Result, SimulationError, SimulationInterrupted, open_result, simulate
    from .model.muscle import MuscleParameters, muscle_parameters
    from .model.swimmer import Swimmer, state_labels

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
    "MuscleParameters": ".model.muscle",
    "muscle_parameters": ".model.muscle",
    "Swimmer": ".model.swimmer",
    "state_labels": ".model.swimmer",
}

__all__ = [
    "Config",
    "ConfigError",
    "MuscleParameters",
    "Result",
    "SimulationError",
    "SimulationInterrupted",
    "Swimmer",
    "__version__",
    "list_presets",
    "load_config",
    "muscle_parameters",
    "open_result",
    "simulate",
    "state_labels",
]


def __getattr__(name: str) -> Any:
    """A public name imported from its module on first use (then cached in the package), or a
    subpackage (``anguilliform.driver``) imported on attribute access."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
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
