"""I/O shared by every layer: the one atomic file writer, the one directory lock, and the module
command lines' argument parser.

Kept at the bottom of the layer map (docs/architecture.md): it imports nothing of the package.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import NoReturn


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


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser whose refusals are one line, ``PROG: error: MESSAGE (--help lists the
    options)``, exit 2, without argparse's usage block before it."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message} (--help lists the options)\n")
        raise SystemExit(2)
