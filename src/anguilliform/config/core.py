"""The whole configuration (:class:`Config`), its validation with messages that name the key, the
value and the allowed range, and dotted-key overrides."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from typing import Any

import annotated_types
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
)  # fmt: skip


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
        """Plain nested dict (TOML-serialisable)."""
        return self.model_dump(exclude_none=True)  # TOML has no null: None means "default"

    def to_toml(self) -> str:
        """The full configuration as TOML text (stored in every result file)."""
        return tomli_w.dumps(self.to_dict())

    def replace(self, overrides: Mapping[str, Any]) -> Config:
        """A new configuration with dotted-key overrides applied (validated)."""
        return _build(_apply_overrides(self.to_dict(), overrides), source=self.name)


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
        raise ConfigError(_format_errors(exc, data)) from None


def _format_errors(exc: ValidationError, data: Mapping[str, Any]) -> str:
    lines = []
    for err in exc.errors():
        key = ".".join(str(p) for p in err["loc"])
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            section = str(err["loc"][0]) if len(err["loc"]) > 1 else None
            model = Config.model_fields[section].annotation if section else Config
            allowed = ", ".join(getattr(model, "model_fields", {}))
            lines.append(f"{key} = {err['input']!r}: unknown key (allowed: {allowed})")
            continue
        if err["type"] == "value_error":
            lines.append(msg.removeprefix("Value error, "))
            continue
        value = err.get("input")
        if isinstance(value, float) and not math.isfinite(value) and len(err["loc"]) == 2:
            what = "not a number" if math.isnan(value) else "not finite"
            lines.append(f"{key} = {value!r}: {what} (allowed: {_allowed(*err['loc'])})")
            continue
        if key:
            lines.append(f"{key} = {err.get('input')!r}: {msg.lower()}")
        else:
            lines.append(msg)
    if len(lines) == 1:  # one error, one line
        return f"invalid configuration: {lines[0]}"
    return "invalid configuration:\n  " + "\n  ".join(lines)


def _allowed(section: Any, name: Any) -> str:
    """The allowed range of a numeric field, e.g. '0 < t_end <= 100000' (for error messages)."""
    model = Config.model_fields[str(section)].annotation
    info = getattr(model, "model_fields", {}).get(str(name))
    if info is None:
        return "a finite number"
    lo: tuple[str, float] | None = None
    hi: tuple[str, float] | None = None
    for c in info.metadata:
        if isinstance(c, annotated_types.Gt):
            lo = (">", float(c.gt))  # type: ignore[arg-type]
        elif isinstance(c, annotated_types.Ge):
            lo = (">=", float(c.ge))  # type: ignore[arg-type]
        elif isinstance(c, annotated_types.Lt):
            hi = ("<", float(c.lt))  # type: ignore[arg-type]
        elif isinstance(c, annotated_types.Le):
            hi = ("<=", float(c.le))  # type: ignore[arg-type]
    extra = ", or inf" if name == "max_step" else ""
    if lo and hi:
        rng = f"{lo[1]:g} {lo[0].replace('>', '<')} {name} {hi[0]} {hi[1]:g}"
    elif lo or hi:
        op, bound = lo or hi  # type: ignore[misc]
        rng = f"{name} {op} {bound:g}"
    else:
        return "any finite number"
    return f"a finite number, {rng}{extra}"
