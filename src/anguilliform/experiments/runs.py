"""A planned run of the reproduction, and what the planning and the report both need.

Below :mod:`.reproduce` (planning and running), :mod:`.reproduce_report` and :mod:`.paper` (the
sections held to the source), so that none of them imports another to learn what a run is.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..config import Config, list_presets, load_config

__all__ = ["INTERPRETATION_BASES", "RunSpec", "experiment_names"]

#: Presets under which each named alternative of spec §10 is run.
INTERPRETATION_BASES = ("control", "no_damping", "no_velocity")


@dataclass(frozen=True)
class RunSpec:
    """One run: a preset with overrides, written to ``DIR/runs/NAME.nc``."""

    name: str  # file stem in DIR/runs
    preset: str
    overrides: dict[str, Any] = field(default_factory=dict)
    group: str = "experiment"  # experiment | convergence | interpretation | extension | ...
    label: str = ""

    def config(self) -> Config:
        return load_config(self.preset, self.overrides)


def experiment_names() -> list[str]:
    """The control case and every experiment preset (those that extend control)."""
    names = [n for n in list_presets() if n not in ("prescribed",)]
    return [
        "control",
        *sorted(n for n in names if n != "control" and load_config(n).drive.kind == "muscle"),
    ]
