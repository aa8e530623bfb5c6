"""anguilliform: the neuromechanical swimmer of McMillen, Williams & Holmes (2008).

Public API (everything else is private)::

    from anguilliform import load_config, simulate, open_result
"""

from ._version import __version__
from .config import Config, ConfigError, list_presets, load_config
from .driver import Result, SimulationError, SimulationInterrupted, open_result, simulate
from .model.muscle import MuscleParameters, muscle_parameters
from .model.swimmer import Swimmer, state_labels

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
