"""The package version, from the installed metadata (one source: ``version`` in pyproject.toml)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("anguilliform")
except PackageNotFoundError:  # not installed (a bare source tree on sys.path)
    __version__ = "0+unknown"
