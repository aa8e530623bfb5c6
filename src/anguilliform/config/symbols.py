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
from typing import Any

import annotated_types
from pydantic.fields import FieldInfo

from .sections import SECTIONS

__all__ = ["SYMBOLS", "ParameterRow", "parameter_rows", "unit_of"]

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
    kind = {int: "any integer", float: "any finite number", str: "any text"}
    return kind.get(ann, "a number, or absent")  # type: ignore[call-overload]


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
