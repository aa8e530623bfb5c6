"""The package version, from the installed metadata (one source: ``version`` in pyproject.toml),
and the provenance every JSON output carries (:func:`provenance`)."""

from __future__ import annotations

import hashlib
from functools import cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

try:
    __version__ = version("anguilliform")
except PackageNotFoundError:  # not installed (a bare source tree on sys.path)
    __version__ = "0+unknown"

#: The pinned dependency lock of a checkout or editable install (src/anguilliform/ -> root).
LOCK_FILE = Path(__file__).resolve().parents[2] / "requirements.lock"


def config_hash(config_toml: str, version: str = __version__) -> str:
    """sha256 (hex) of a resolved configuration (its full TOML, as stored in every result file)
    and the package version: what determines a run's result. Its first 20 digits are the run's
    sweep point key (experiments/sweep: ``point_key``)."""
    return hashlib.sha256(f"anguilliform {version}\n{config_toml}".encode()).hexdigest()


@cache
def lock_hash() -> str | None:
    """sha256 (hex) of ``requirements.lock`` at the repository root; None without the file (an
    installed wheel, or a checkout before the lock existed)."""
    try:
        return hashlib.sha256(LOCK_FILE.read_bytes()).hexdigest()
    except OSError:
        return None


def provenance(config: Any = None) -> dict[str, str | None]:
    """``{"anguilliform_version", "config_hash", "lock_hash"}`` for a JSON output.

    ``config``: a :class:`~anguilliform.config.Config` (anything with ``to_toml()``), its TOML
    text, or None (``config_hash`` null: an output of no single configuration).
    """
    toml = config.to_toml() if hasattr(config, "to_toml") else config
    return {
        "anguilliform_version": __version__,
        "config_hash": None if toml is None else config_hash(str(toml)),
        "lock_hash": lock_hash(),
    }
