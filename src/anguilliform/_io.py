"""Infrastructure shared by every layer: the one atomic file writer, the one directory lock and
the one progress bar.

Kept at the bottom of the layer map (docs/architecture.md): it imports nothing of the package.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; it replaces ``path`` when the block succeeds.

    On any error (including KeyboardInterrupt) the temporary file is removed and ``path`` is left
    as it was, so a crash never leaves a half-written result or a stray ``.tmp`` file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


class DirectoryLocked(OSError):
    """Another process holds the lock of a directory; ``pid`` is the holder's (None: unknown)."""

    def __init__(self, path: Path, pid: int | None):
        super().__init__(f"{path}: held by pid {pid if pid is not None else 'unknown'}")
        self.path = path
        self.pid = pid


@contextlib.contextmanager
def directory_lock(directory: str | Path, name: str = ".lock") -> Iterator[Path]:
    """Hold an exclusive OS lock (``fcntl.flock``, non-blocking) on ``directory/name`` for the block.

    The holder's pid is written into the file. Raises :class:`DirectoryLocked` (with the holder's
    pid) if another process, or another open of the same file, holds it, and ``OSError`` if the
    file cannot be created (a read-only directory). The OS drops the lock when its holder exits,
    even by ``kill -9``; on a system without ``fcntl`` (Windows) nothing is locked.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield Path(directory) / name
        return
    path = Path(directory) / name
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            text = os.pread(fd, 32, 0).decode(errors="replace").strip()
            raise DirectoryLocked(path, int(text) if text.isdigit() else None) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        os.close(fd)  # releases the lock


class ProgressBar:
    """A rich progress bar, shown only once the work has lasted ``delay`` seconds of wall time.

    ``total`` is in the caller's unit (simulated seconds, runs); ``fmt`` is a rich format string
    for the count column, e.g. ``"{task.completed:.2f}/{task.total:.2f} s"``; ``fields`` are extra
    task fields shown by ``columns`` (rich format strings).
    """

    def __init__(
        self,
        label: str,
        total: float,
        *,
        completed: float = 0.0,
        fmt: str | None = None,
        columns: tuple[str, ...] = (),
        delay: float = 0.0,
        transient: bool = False,
        **fields: Any,
    ) -> None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            ProgressColumn,
            TextColumn,
            TimeRemainingColumn,
        )

        count: ProgressColumn = TextColumn(fmt) if fmt else MofNCompleteColumn()
        # redrawn by update() only: no refresh thread, so that sweep and reproduce can fork their
        # workers from this process with no other thread holding a lock (experiments/_workers.py)
        self._p = Progress(
            TextColumn(label),
            BarColumn(),
            count,
            *(TextColumn(c) for c in columns),
            TimeRemainingColumn(),
            transient=transient,
            auto_refresh=False,
        )
        self._task = self._p.add_task(label, total=total, completed=completed, **fields)  # type: ignore[arg-type]
        self._t0 = time.perf_counter()
        self._delay = delay
        self._drawn = -math.inf  # when the bar was last redrawn (perf_counter, s)
        self._started = False
        self._maybe_start()

    def _maybe_start(self) -> None:
        if not self._started and time.perf_counter() - self._t0 >= self._delay:
            self._p.start()
            self._started = True

    def update(
        self, *, completed: float | None = None, advance: float = 0.0, **fields: Any
    ) -> None:
        """Set the completed amount or advance it; ``fields`` update the extra columns."""
        self._maybe_start()
        self._p.update(self._task, completed=completed, advance=advance, **fields)
        now = time.perf_counter()
        if self._started and now - self._drawn >= 0.1:  # a redraw costs ~1 ms on a terminal
            self._p.refresh()
            self._drawn = now

    @property
    def elapsed(self) -> float:
        """Wall time since the bar was created (s)."""
        return time.perf_counter() - self._t0

    def close(self) -> None:
        if self._started:
            self._p.stop()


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
    import hashlib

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
