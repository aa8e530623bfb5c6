"""Reading configurations: the shipped presets, TOML files with ``extends`` chains, and
:func:`load_config`."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from .core import Config, _apply_overrides, _build, _merge, parse_value
from .sections import ConfigError


def _preset_dir() -> Any:
    return resources.files("anguilliform") / "presets"


def list_presets() -> dict[str, str]:
    """Names of the shipped presets and their one-line descriptions."""
    out = {}
    for entry in sorted(_preset_dir().iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text())
            out[entry.name[:-5]] = str(data.get("description", ""))
    return out


def _loads(text: str, where: str) -> dict[str, Any]:
    """Parse TOML; a syntax error or a duplicate key becomes a one-line ConfigError naming the file
    and the line (tomllib's message carries '(at line L, column C)')."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: invalid TOML: {exc}") from None


def _read_toml(
    name_or_path: str | Path, base_dir: Path | None = None
) -> tuple[dict[str, Any], str, Path | None]:
    """(data, name, directory of the file or None for a preset). A relative ``.toml`` path is
    taken relative to ``base_dir`` (the directory of the including file) when given."""
    path = Path(name_or_path)
    if path.suffix == ".toml":
        if base_dir is not None and not path.is_absolute():
            path = base_dir / path
        if path.exists():
            try:
                text = path.read_text()
            except (OSError, UnicodeDecodeError) as exc:
                raise ConfigError(f"{path}: cannot read: {exc}") from None
            return _loads(text, str(path)), path.stem, path.resolve().parent
        if base_dir is not None:
            raise ConfigError(f"extends = {str(name_or_path)!r}: no file {str(path)!r}")
    entry = _preset_dir() / f"{name_or_path}.toml"
    if not entry.is_file():
        names = ", ".join(list_presets())
        raise ConfigError(f"no preset or TOML file named {str(name_or_path)!r} (presets: {names})")
    return _loads(entry.read_text(), f"preset {name_or_path}"), str(name_or_path), None


def _resolve(
    name_or_path: str | Path, seen: tuple[str, ...] = (), base_dir: Path | None = None
) -> tuple[dict[str, Any], str]:
    data, name, here = _read_toml(name_or_path, base_dir)
    ident = str(here / f"{name}.toml") if here else name
    if ident in seen:
        raise ConfigError(f"extends: cycle through presets {' -> '.join((*seen, ident))}")
    parent = data.pop("extends", None)
    if parent is not None:
        if not isinstance(parent, str):
            raise ConfigError(f"extends = {parent!r}: must be the name of a preset (a string)")
        base, _ = _resolve(parent, (*seen, ident), here)  # a file path: relative to this file
        base.pop("description", None)
        data = _merge(base, data)
    return data, name


def load_config(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None) -> Config:
    """Load a preset by name (or a TOML file by path) and apply dotted-key overrides.

    Parameters
    ----------
    name_or_path
        A preset name (see :func:`list_presets`) or the path of a ``.toml`` file.
    overrides
        ``{"section.key": value}``; string values from the command line are parsed as TOML values.

    Raises
    ------
    ConfigError
        For an unknown preset, key or section, or a value outside its allowed range.
    """
    data, name = _resolve(name_or_path)
    ov = {k: parse_value(v) if isinstance(v, str) else v for k, v in (overrides or {}).items()}
    return _build(_apply_overrides(data, ov), source=name)
