"""The paper's symbols of the configuration keys, and the parameter reference read from the models.

:data:`SYMBOLS` is the one map from a dotted key to its symbol in McMillen, Williams & Holmes
(2008) and docs/model.md (a key the paper has no symbol for is absent). :func:`parameter_rows`
walks the pydantic sections and yields, for every key, its symbol, unit, default, allowed range and
description: the documentation's parameter reference and ``anguilliform config show`` are made
from it, never written by hand. A field's unit is ``json_schema_extra={"unit": ...}`` when given,
else the first parenthesised unit of its description ("body length l (m)" -> "m").
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import annotated_types
import tomli_w
from pydantic.fields import FieldInfo

from .sections import SECTIONS

if TYPE_CHECKING:
    from .core import Config

__all__ = ["SYMBOLS", "ParameterRow", "annotated_toml", "parameter_rows", "unit_of"]

#: Dotted key -> the paper's symbol (docs/model.md; S n: the supplement's equation n).
SYMBOLS: dict[str, str] = {
    "simulation.n_links": "N",
    "body.length": "l",
    "body.semi_height": "a",
    "body.head_half_width": "b₀",
    "body.density": "ρ",
    "body.young_modulus": "E",
    "body.damping": "γ̄",
    "fluid.added_mass_coefficient": "C_a",
    "fluid.density": "ρ_f",
    "fluid.viscosity": "μ",
    "fluid.normal_coefficient": "C_N",
    "fluid.tangential_coefficient": "c_T",
    "drive.amplitude": "K",
    "drive.wavelength": "λ_κ",
    "drive.frequency": "f",
    "activation.frequency": "f",
    "activation.duty": "d",
    "activation.wavelength": "λ_a",
    "muscle.parameter_set": "k₁…k₅, P₀, λ₂, α_m, α_p (Table M1)",
    "muscle.force_density": "ζ",
    "muscle.curvature_gain": "c_ζ",
    "muscle.constant_lambda": "λ",
    "muscle.constant_alpha": "α",
    "cpg.coupling_descending": "a_d",
    "cpg.coupling_ascending": "a_a",
    "cpg.phase_bias": "φ",
    "cpg.feedback_gain": "g",
}

# the atoms a unit is written with in the descriptions: "N s/m^2", "kg/m^3", "rad/s per unit strain"
_ATOM = r"(?:m|s|Pa|Hz|kg|N|rad|1|dimensionless|body lengths|per unit strain)(?:\^\d)?"
_UNIT = re.compile(rf"{_ATOM}(?:[ /]{_ATOM})*")
_PAREN = re.compile(r"(?:^|\s)\(([^()]*)\)")  # "b(s)" is a function, not a unit


def unit_of(description: str) -> str:
    """The unit written in a description: the comma-separated units at the start of its first
    parenthesised group that holds one ("" if none: a count, a switch, a name)."""
    for group in _PAREN.findall(description):
        parts = [p.strip() for p in group.split(";")[0].split(",")]
        units = []
        for p in parts:
            if not _UNIT.fullmatch(p):
                break
            units.append(p)
        if units:
            return ", ".join(units)
    return ""


@dataclass(frozen=True)
class ParameterRow:
    """One key of the configuration, as the parameter reference shows it."""

    key: str  # dotted: "body.damping"
    symbol: str  # the paper's, or ""
    unit: str  # "" when the key has none
    default: Any
    allowed: str  # "0 < x <= 100", "'auto', 'dopri5', ...", "true or false"
    description: str


def _allowed(info: FieldInfo) -> str:
    """The allowed values of a field: its bounds, its choices, or its type."""
    lo = hi = ""
    for c in info.metadata:
        if isinstance(c, annotated_types.Gt):
            lo = f"{c.gt:g} <"
        elif isinstance(c, annotated_types.Ge):
            lo = f"{c.ge:g} ≤"
        elif isinstance(c, annotated_types.Lt):
            hi = f"< {c.lt:g}"
        elif isinstance(c, annotated_types.Le):
            hi = f"≤ {c.le:g}"
    ann = info.annotation
    args = getattr(ann, "__args__", ())
    if getattr(ann, "__origin__", None) is not None and all(isinstance(a, str) for a in args):
        return ", ".join(repr(a) for a in args)  # a Literal's choices
    if ann is bool:
        return "true or false"
    if lo or hi:
        return " ".join(x for x in (lo, "x", hi) if x)
    kind: dict[Any, str] = {int: "any integer", float: "any finite number", str: "any text"}
    return kind.get(ann, "a number, or absent")


def parameter_rows() -> Iterator[ParameterRow]:
    """Every key of every section, in the sections' order and the fields' order."""
    for section, model in SECTIONS.items():
        for name, info in model.model_fields.items():
            key = f"{section}.{name}"
            description = info.description or ""
            extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
            unit = str(extra.get("unit") or unit_of(description))
            yield ParameterRow(
                key, SYMBOLS.get(key, ""), unit, info.default, _allowed(info), description
            )


def _comment(row: ParameterRow) -> str:
    """``Pa (E)``: the unit and the paper's symbol of a key, what it has of them."""
    parts = [row.unit] if row.unit else []
    if row.symbol:
        parts.append(f"({row.symbol})")
    return "  # " + " ".join(parts) if parts else ""


def annotated_toml(config: Config, header: str = "") -> str:
    """``config`` as TOML, every key with its unit and paper symbol as a trailing comment.

    ``load_config`` of the text (written to a ``.toml`` file) equals ``config``: the comments are
    TOML comments, and a key that is absent (None: its default rule) is written as a comment.
    """
    data = config.to_dict()
    rows = {r.key: r for r in parameter_rows()}
    lines = [f"# {line}" for line in header.splitlines()]
    lines += [f"{k} = {_value(data[k])}" for k in ("name", "description") if k in data]
    for section in SECTIONS:
        lines += ["", f"[{section}]"]
        for name in type(getattr(config, section)).model_fields:
            row = rows[f"{section}.{name}"]
            if name in data[section]:
                lines.append(f"{name} = {_value(data[section][name])}{_comment(row)}")
            else:
                lines.append(f"# {name}: absent, {row.description}")
    return "\n".join(lines) + "\n"


def _value(value: Any) -> str:
    """One TOML value as tomli-w writes it (strings quoted, inf as inf, booleans lower case)."""
    return tomli_w.dumps({"v": value}).removeprefix("v = ").strip()
