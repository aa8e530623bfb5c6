"""Numba's on-disk cache of the compiled layers (``model/``, ``numerics/``) kept consistent with
their sources: called by the driver before a run compiles anything (and by the command line and
the test session), never on import."""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

from .._io import write_text_atomic

_PACKAGE = Path(__file__).parent.parent


@functools.cache
def drop_stale_kernels() -> bool:
    """:func:`drop_stale_kernel_cache` of ``model/`` and ``numerics/``, once per process (the
    first call decides; later ones return its answer): True when it removed a cache."""
    return drop_stale_kernel_cache(_PACKAGE / "model", _PACKAGE / "numerics")


def drop_stale_kernel_cache(*packages: Path) -> bool:
    """Delete numba's cached machine code of ``packages`` when any of their sources changed.

    numba keys a cached function by its own file only, so after an edit of a force term the cached
    right-hand side (compiled with the old term inlined) would be loaded as it is. A digest of every
    source file of the compiled layers, kept beside the cache, detects the edit; the stale cache is
    then removed and numba recompiles. Returns True when it removed a cache. Only numba's default
    cache location (``__pycache__`` next to the sources) is handled: with ``NUMBA_CACHE_DIR`` set,
    or a read-only tree (numba then caches in the user's directory), clear that cache yourself after
    editing a kernel. Errors (an unreadable file, a concurrent process) leave the cache as it is.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    stamp = packages[0] / "__pycache__" / "kernel-sources.sha256"
    try:
        digest = hashlib.sha256()
        for pkg in packages:
            for src in sorted(pkg.glob("*.py")):
                if src.name.startswith(".") or not src.is_file():  # editor lock files, dead links
                    continue
                text = src.read_bytes()
                if b"njit" in text or b"overload" in text:  # only sources of compiled code count
                    digest.update(src.name.encode() + text)
        new = digest.hexdigest()
        if stamp.exists() and stamp.read_text() == new:
            return False
        for pkg in packages:
            for cached in (pkg / "__pycache__").glob("*.nb[ic]"):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        write_text_atomic(stamp, new)
    except OSError:
        return False
    return True
