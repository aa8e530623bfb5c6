"""Numba's on-disk cache of the compiled layers (``model/``, ``numerics/``) kept consistent with
their sources: called by the driver before a run compiles anything (and by the command line and
the test session), never on import; and whether it holds a run's right-hand side (the command
line's notice that a first run compiles)."""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path
from typing import Any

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


def rhs_cached(p: Any) -> bool | None:
    """Whether numba's on-disk cache holds the right-hand side compiled for parameters of the type
    of ``p`` (a ``SwimmerParams``: one specialisation per combination of force terms switched on),
    so that a run loads it instead of compiling; None when it cannot tell (this reads numba's cache
    index through its internals, which a numba release may change)."""
    try:
        import numpy as np
        from numba import typeof

        from ..model.rhs import rhs_kernel

        sig = (typeof(0.0), typeof(np.zeros(1)), typeof(p))
        kernel: Any = rhs_kernel  # numba's Dispatcher: its cache and target are not typed
        cache = kernel._cache
        key = cache._index_key(sig, kernel.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # an informational check: never an error of the run
        return None
