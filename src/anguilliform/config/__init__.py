"""Validated, immutable configuration (spec: model.md; the keys: :mod:`.sections`).

A configuration is a TOML document with the sections ``simulation``, ``body``, ``fluid``, ``drive``,
``activation`` and ``muscle``. Named presets ship in ``anguilliform/presets``; a preset may say
``extends = "<other preset>"`` and override keys. Every field is in SI units (the comment beside it
gives the unit); the paper's mm, mN/mm² and cm are converted in :mod:`anguilliform.units` only.

Invalid input raises :class:`ConfigError`, whose message names the key, the value and the allowed range.
"""

from .core import Config, parse_value
from .core import _build as _build  # used by tests and Config.replace callers
from .loading import list_presets, load_config
from .sections import (
    ActivationConfig,
    BodyConfig,
    ConfigError,
    CpgConfig,
    DriveConfig,
    FluidConfig,
    MuscleConfig,
    SimulationConfig,
)

__all__ = [
    "ActivationConfig",
    "BodyConfig",
    "Config",
    "ConfigError",
    "CpgConfig",
    "DriveConfig",
    "FluidConfig",
    "MuscleConfig",
    "SimulationConfig",
    "list_presets",
    "load_config",
    "parse_value",
]
