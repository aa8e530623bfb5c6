"""The whole configuration (:class:`Config`), its validation with messages that name the key, the
value and the allowed range, and dotted-key overrides."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from typing import Any, Self

import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .sections import (
    ActivationConfig,
    BodyConfig,
    ConfigError,
    CpgConfig,
    DriveConfig,
    FluidConfig,
    MuscleConfig,
    SimulationConfig,
    format_errors,
    resolved_tolerances,
)

_MISSING: Any = object()


class Config(BaseModel):
    """A complete, validated, immutable configuration."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field("custom", description="preset name or file stem")
    description: str = Field("", description="one line shown by `anguilliform presets`")
    simulation: SimulationConfig = SimulationConfig()
    body: BodyConfig = BodyConfig()
    fluid: FluidConfig = FluidConfig()
    drive: DriveConfig = DriveConfig()
    activation: ActivationConfig = ActivationConfig()
    muscle: MuscleConfig = MuscleConfig()
    cpg: CpgConfig = CpgConfig()

    @model_validator(mode="after")
    def _tolerances(self) -> Config:
        """``simulation.rtol`` and ``atol``, where not given, from ``simulation.accuracy`` and the
        drive (:data:`~.tolerances.TOLERANCES`). A given one is kept, each key on its own; which were
        given stays in the section's ``model_fields_set``, so that :meth:`replace` re-resolves the
        others (a changed drive or accuracy level changes them)."""
        sim = self.simulation
        given = sim.model_fields_set
        if {"rtol", "atol"} <= given:
            return self
        rtol, atol = resolved_tolerances(sim.accuracy, self.drive.kind)
        values = {
            **dict(sim),
            "rtol": sim.rtol if "rtol" in given else rtol,
            "atol": sim.atol if "atol" in given else atol,
        }
        resolved = SimulationConfig.model_construct(_fields_set=set(given), **values)
        object.__setattr__(self, "simulation", resolved)  # frozen: set once, while validating
        return self

    @model_validator(mode="after")
    def _cross_checks(self) -> Config:
        period = 1.0 / self.frequency
        if self.simulation.t_end < period - 1e-12:
            raise ValueError(
                f"simulation.t_end = {self.simulation.t_end}: must be at least one cycle "
                f"(>= {period:g} s) so that cycle metrics exist"
            )
        if self.simulation.output_interval > period / 8:
            raise ValueError(
                f"simulation.output_interval = {self.simulation.output_interval}: must be <= "
                f"{period / 8:g} s (an eighth of a cycle) to resolve the waves"
            )
        return self

    @property
    def frequency(self) -> float:
        """Frequency of the drive (Hz): the prescribed wave's or the activation's."""
        return (
            self.drive.frequency if self.drive.kind == "prescribed" else self.activation.frequency
        )

    @property
    def stiffness_scaling(self) -> str:
        """The stiffness scaling in force ('auto' resolved by the drive, spec §4)."""
        if self.body.stiffness_scaling != "auto":
            return self.body.stiffness_scaling
        return "ab3" if self.drive.kind == "prescribed" else "ab2"

    @property
    def muscle_driven(self) -> bool:
        """True for the drives with muscles ('muscle' and 'cpg')."""
        return self.drive.kind in ("muscle", "cpg")

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (TOML-serialisable), with the resolved ``simulation.rtol`` and
        ``atol``: a result file's configuration reloads to the same run, whatever the defaults."""
        return self.model_dump(exclude_none=True)  # TOML has no null: None means "default"

    def _given(self) -> dict[str, Any]:
        """:meth:`to_dict` without the tolerances resolved from ``simulation.accuracy`` (not
        given), the base of :meth:`replace` and :meth:`model_copy`."""
        data = self.to_dict()
        given = self.simulation.model_fields_set
        data["simulation"] = {
            k: v for k, v in data["simulation"].items() if k not in ("rtol", "atol") or k in given
        }
        return data

    def to_toml(self) -> str:
        """The full configuration as TOML text (stored in every result file)."""
        return tomli_w.dumps(self.to_dict())

    def replace(self, overrides: Mapping[str, Any] | str, value: Any = _MISSING) -> Config:
        """A new configuration with dotted-key overrides applied, validated as ``--set`` is.

        ``cfg.replace("body.damping", 30.0)`` or ``cfg.replace({"body.damping": 30.0, ...})``;
        an invalid value raises :class:`ConfigError` naming the key, the value and the range.
        """
        if isinstance(overrides, str):
            if value is _MISSING:
                raise TypeError(f"replace({overrides!r}): give the value too")
            overrides = {overrides: value}
        elif value is not _MISSING:
            raise TypeError("replace(mapping, value): give a mapping or a key and a value")
        return _build(_apply_overrides(self._given(), overrides), source=self.name)

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Self:
        """A copy with ``update`` applied, validated (pydantic's own copy skips validation).

        A section may be given as a section object or as a mapping of some of its keys (merged
        into the current section). Raises :class:`ConfigError`, as ``replace`` and ``--set``.
        """
        if not update:
            return super().model_copy(deep=deep)
        over = {k: _section_dict(v) if isinstance(v, BaseModel) else v for k, v in update.items()}
        return _build(_merge(self._given(), over), source=self.name)  # type: ignore[return-value]


def _section_dict(section: BaseModel) -> dict[str, Any]:
    """A section's keys; a simulation section's tolerances only where given (not resolved)."""
    data = section.model_dump()
    if isinstance(section, SimulationConfig):
        given = section.model_fields_set
        data = {k: v for k, v in data.items() if k not in ("rtol", "atol") or k in given}
    return data


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = _merge(dict(out[k]), v)
        else:
            out[k] = v
    return out


def parse_value(text: str) -> Any:
    """Parse a command-line value as a TOML value, falling back to a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _apply_overrides(data: dict[str, Any], overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    data = _merge(data, {})
    for key, value in (overrides or {}).items():
        parts = key.split(".")
        if len(parts) != 2 or not all(parts):
            raise ConfigError(f"override key {key!r}: must be 'section.key' (e.g. body.taper)")
        section, field = parts
        if section not in Config.model_fields or section in ("name", "description"):
            allowed = ", ".join(k for k in Config.model_fields if k not in ("name", "description"))
            raise ConfigError(
                f"{key} = {value!r}: unknown section {section!r} (allowed: {allowed})"
            )
        data[section] = {**data.get(section, {}), field: value}
    return data


def _build(data: dict[str, Any], source: str) -> Config:
    data = {k: v for k, v in data.items() if k != "extends"}
    data.setdefault("name", source)
    try:
        return Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_errors(exc, list(Config.model_fields))) from None
