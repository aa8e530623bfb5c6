"""anguilliform: the neuromechanical swimmer of McMillen, Williams & Holmes (2008).

Public API (everything else is private)::

    from anguilliform import load_config, simulate, open_result
"""

from pathlib import Path as _Path

from ._io import drop_stale_kernel_cache as _drop_stale_kernel_cache

# before any kernel is loaded: an edited force term must not run through a stale compiled rhs
_drop_stale_kernel_cache(_Path(__file__).parent / "model", _Path(__file__).parent / "numerics")

from ._version import __version__  # noqa: E402
from .config import Config, ConfigError, list_presets, load_config  # noqa: E402
from .model.muscle import MuscleParameters, muscle_parameters  # noqa: E402
from .model.swimmer import Swimmer, state_labels  # noqa: E402
from .simulate import Result, SimulationError, SimulationInterrupted, open_result, simulate  # noqa: E402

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
