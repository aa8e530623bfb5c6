"""Shipped reading overlays (``readings/<name>.toml``): listing, loading, applying to a preset,
and writing one from a search's row."""

from __future__ import annotations

import json
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from ..._io import write_text_atomic
from ...config import ConfigError, load_config
from .design import FITTED_LABEL, describe, reading_overrides

__all__ = ["apply_reading", "list_readings", "load_reading", "write_overlay"]


def _reading_dir() -> Any:
    return resources.files("anguilliform") / "readings"


def list_readings() -> dict[str, str]:
    """Shipped reading overlays and their one-line descriptions (all fitted to the claims)."""
    d = _reading_dir()
    if not d.is_dir():
        return {}
    out = {}
    for entry in sorted(d.iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            out[entry.name[:-5]] = str(tomllib.loads(entry.read_text()).get("description", ""))
    return out


def load_reading(name_or_path: str | Path) -> dict[str, Any]:
    """The dotted-key overrides of a reading overlay (a shipped name or a TOML file)."""
    path = Path(name_or_path)
    if path.suffix == ".toml" and path.exists():
        data = tomllib.loads(path.read_text())
    else:
        entry = _reading_dir() / f"{name_or_path}.toml"
        if not entry.is_file():
            names = ", ".join(list_readings()) or "none shipped"
            raise ConfigError(f"no reading named {str(name_or_path)!r} (readings: {names})")
        data = tomllib.loads(entry.read_text())
    out: dict[str, Any] = {}
    for sec, vals in data.items():
        if isinstance(vals, dict):
            out.update({f"{sec}.{k}": v for k, v in vals.items()})
    return out


def apply_reading(preset: str, reading: dict[str, Any]) -> dict[str, Any]:
    """Overrides that apply a reading overlay to a preset (damping magnitude relative, see
    :func:`_experiment_overrides`)."""
    over = dict(reading)
    if "body.damping_factor" in over:
        f = float(over.pop("body.damping_factor"))
        over["body.damping"] = load_config(preset).body.damping * f
    return over


def write_overlay(path: Path, name: str, point: dict[str, Any], row: dict[str, Any]) -> None:
    """Write a reading overlay TOML (the reading's overrides and its own c_ζ)."""
    import tomli_w

    over = reading_overrides(point)
    data: dict[str, dict[str, Any]] = {}
    for k, v in over.items():
        sec, key = k.split(".")
        if key == "damping":  # relative to each preset's own γ̄
            key, v = "damping_factor", v / load_config("control").body.damping
        data.setdefault(sec, {})[key] = v
    m = row["metrics"]
    data.setdefault("muscle", {})["curvature_gain"] = round(float(m["curvature_gain"]), 6)
    desc = (
        f"{FITTED_LABEL.capitalize()} (readings-search): {describe(point)}; "
        f"{int(m['claims_reproduced'])}/13 claims, RMS ratio distance {m['ratio_distance']:.3f}"
    )
    head = f"description = {json.dumps(desc, ensure_ascii=False)}\n"
    write_text_atomic(path, head + "\n" + tomli_w.dumps(data))
