"""What the explorer's controls set: one configuration key each, with its label, unit and slider
range, and the configuration they make together (validated as ``anguilliform run`` validates).

The slider ranges are only the widgets' travel: a value typed into a slider's box may lie outside
it, and the configuration's own validation (:class:`~anguilliform.config.ConfigError`, one line
naming the key, the value and the allowed range) decides what is accepted.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..config import Config, ConfigError, list_presets, load_config
from ..experiments.claims import CLAIMS, Quantity
from ..experiments.readings import apply_reading, list_readings, load_reading

__all__ = [
    "NUMBERS",
    "SWITCHES",
    "Number",
    "Switch",
    "experiments",
    "make_config",
    "published",
    "readings",
    "widget_values",
]


@dataclass(frozen=True)
class Number:
    """A numeric configuration key on a slider: ``start``..``end`` by ``step`` (in ``unit``)."""

    key: str
    label: str
    unit: str
    start: float
    end: float
    step: float
    integer: bool = False

    @property
    def title(self) -> str:
        return f"{self.label} ({self.unit})" if self.unit else self.label


@dataclass(frozen=True)
class Switch:
    """A boolean or categorical configuration key: a switch or a choice of ``options``."""

    key: str
    label: str
    options: tuple[str, ...] = ()


#: The sliders, in the order shown (units as docs/parameters.md; the ranges in config/sections.py).
NUMBERS: tuple[Number, ...] = (
    Number("body.young_modulus", "E, Young's modulus", "Pa", 0.0, 20000.0, 100.0),
    Number("body.damping", "γ̄, internal damping", "N s/m²", 0.0, 500.0, 5.0),
    Number("muscle.force_density", "ζ, force density", "1", 0.0, 0.2, 0.005),
    Number("muscle.curvature_gain", "c_ζ, curvature gain", "1", 0.0, 40.0, 0.5),
    Number("body.taper", "taper", "1", 0.0, 0.95, 0.05),
    Number("activation.frequency", "f, frequency", "Hz", 0.25, 4.0, 0.05),
    Number("activation.duty", "duty", "cycle", 0.05, 0.95, 0.01),
    Number("activation.wavelength", "λ, activation wavelength", "body lengths", 0.25, 4.0, 0.05),
    Number("simulation.n_links", "N, links", "1", 6, 84, 1, integer=True),
    Number("fluid.added_mass_coefficient", "C_a, added mass", "1", 0.0, 3.0, 0.05),
)
#: The switches and choices.
SWITCHES: tuple[Switch, ...] = (
    Switch("fluid.model", "fluid model", ("resistive", "reactive", "combined")),
    Switch("fluid.enabled", "water"),
    Switch("muscle.length_dependence", "L: length dependence λ(l_c)"),
    Switch("muscle.velocity_dependence", "V: velocity dependence α(v_c)"),
)
#: The reading picker's entry for the spec's own defaults.
NO_READING = "none (the spec's defaults)"


def experiments() -> dict[str, str]:
    """The muscle-driven presets (the control and every lesion) with their descriptions."""
    return {k: v for k, v in list_presets().items() if load_config(k).drive.kind == "muscle"}


def readings() -> list[str]:
    """The reading picker's entries: the spec's defaults first, then the shipped overlays."""
    return [NO_READING, *list_readings()]


def _reading_overrides(preset: str, reading: str) -> dict[str, Any]:
    return {} if reading == NO_READING else apply_reading(preset, load_reading(reading))


def _get(config: Config, key: str) -> Any:
    section, name = key.split(".")
    return getattr(getattr(config, section), name)


def widget_values(preset: str, reading: str) -> dict[str, Any]:
    """Every control's value in the preset with the reading applied (what the widgets show)."""
    config = load_config(preset, _reading_overrides(preset, reading))
    keys = [n.key for n in NUMBERS] + [s.key for s in SWITCHES]
    return {key: _get(config, key) for key in keys}


def make_config(
    preset: str, reading: str, values: Mapping[str, Any]
) -> tuple[Config, dict[str, Any]]:
    """The configuration of the controls: the preset, the reading, then each control's value that
    differs from the preset's (the ``--set`` overrides, also returned). Raises ConfigError."""
    base = widget_values(preset, reading)
    sets = {}
    for key, value in values.items():
        if key not in base:
            raise ConfigError(
                f"{key} = {value!r}: not a control of the explorer (allowed: {', '.join(base)})"
            )
        if value != base[key]:
            sets[key] = value
    return load_config(preset, {**_reading_overrides(preset, reading), **sets}), sets


#: Metric name of each published quantity's label (experiments/claims.py).
_METRIC = {
    "ratio": "wave_speed_ratio",
    "swimming speed": "swim_speed",
    "slip": "slip",
    "curvature wave speed": "curvature_wave_speed",
}


def published(experiment: str) -> dict[str, str]:
    """The source's published values for an experiment, by metric name, as printed (claims
    P1–P13; "≈ 1" where the source says so)."""
    found = {}
    for claim in CLAIMS:
        for part in claim.parts:
            if isinstance(part, Quantity) and part.experiment == experiment:
                v, d = part.published, part.decimals  # d = 1: a value in words
                text = f"{v:.{d}f}" if d >= 2 else f"{v:g}"
                found[_METRIC[part.label]] = f"≈ {text}" if "≈" in claim.claim else text
    return found
