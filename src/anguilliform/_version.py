"""The package version, from the installed metadata (one source: ``version`` in pyproject.toml),
and the provenance every JSON output carries (:func:`provenance`)."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    __version__: str

#: The pinned dependency lock of a checkout or editable install (src/anguilliform/ -> root).
LOCK_FILE = Path(__file__).resolve().parents[2] / "requirements.lock"


@cache
def package_version() -> str:
    """The installed distribution's version ("0+unknown" for a bare source tree on sys.path)."""
    from importlib.metadata import PackageNotFoundError, version  # ~50 ms: only when asked

    try:
        return version("anguilliform")
    except PackageNotFoundError:
        return "0+unknown"


def __getattr__(name: str) -> Any:
    """``__version__``, read from the installed metadata on first use (PEP 562)."""
    if name == "__version__":
        return package_version()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def config_hash(config_toml: str, version: str | None = None) -> str:
    """sha256 (hex) of a resolved configuration (its full TOML, as stored in every result file)
    and the package version (default: this one): what determines a run's result. Its first 20
    digits are the run's sweep point key (experiments/sweep: ``point_key``)."""
    import hashlib

    version = package_version() if version is None else version
    return hashlib.sha256(f"anguilliform {version}\n{config_toml}".encode()).hexdigest()


@cache
def lock_hash() -> str | None:
    """sha256 (hex) of ``requirements.lock`` at the repository root; None without the file (an
    installed wheel, or a checkout before the lock existed)."""
    import hashlib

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
        "anguilliform_version": package_version(),
        "config_hash": None if toml is None else config_hash(str(toml)),
        "lock_hash": lock_hash(),
    }
