"""The journal of a sweep: one JSON line per finished run (appended, flushed, fsynced), and the
results table ``results.nc`` derived from it."""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..._io import atomic_path
from ...driver import cf_global_attributes
from .table import table_attrs

_HELD = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM for the block: their handlers run when it ends (main thread only,
    where Python runs signal handlers; a thread's signal mask would not do, since the kernel hands
    a process's signal to any thread that does not block it, the pool's threads among them)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []

    def hold(signum: int, frame: Any) -> None:
        held.append(signum)

    old = {s: signal.signal(s, hold) for s in _HELD}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        if held:
            handler = old[signal.Signals(held[0])]
            if callable(handler):
                handler(held[0], None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(held[0])


__all__ = ["Journal"]

log = logging.getLogger(__name__)


#: The fields every journal line has, and their types.
_ROW: dict[str, type | tuple[type, ...]] = {
    "key": str,
    "index": int,
    "point": dict,
    "status": str,
    "error": str,
    "metrics": dict,
    "wall_time_s": (int, float),
}


class Journal:
    """Append-only record of finished runs; the results table is derived from it.

    A line that is not JSON (a torn write) or lacks a field is skipped with a warning: its run is
    simply redone. Appending after a torn last line starts on a new line.
    """

    def __init__(self, out: Path):
        self.path = out / "journal.jsonl"
        self.out = out
        self.rows: dict[str, dict[str, Any]] = {}
        self._torn = False
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        self._torn = bool(data) and not data.endswith(b"\n")
        for n, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
            if not line.strip():
                continue
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                log.warning(
                    "%s line %d: not valid JSON (a torn write?), skipped; that run is redone",
                    self.path,
                    n,
                )
                continue
            bad = [
                k for k, t in _ROW.items() if not isinstance(r, dict) or not isinstance(r.get(k), t)
            ]
            if bad:
                log.warning(
                    "%s line %d: no valid %s, skipped; that run is redone",
                    self.path,
                    n,
                    ", ".join(bad),
                )
                continue
            self.rows[r["key"]] = r

    def add(self, row: dict[str, Any]) -> None:
        # SIGINT/SIGTERM held until the row is both on disk and in memory: an interrupt between the
        # two made the table (written from memory at the interrupt) hold a run the journal did not,
        # and the resume redo it (seen under load in test_interrupt_..._resumes)
        with _signals_held():
            with self.path.open("a") as f:
                if self._torn:
                    f.write("\n")
                    self._torn = False
                f.write(json.dumps(row, default=float) + "\n")
                f.flush()
                os.fsync(f.fileno())
            self.rows[row["key"]] = row

    def write_table(self, keys: Sequence[str], attrs: dict[str, Any] | None = None) -> Path:
        """Rewrite results.nc atomically: one row per finished run, in design order; ``attrs``
        become the file's global attributes (the sweep's provenance), besides the CF ones; every
        column has its ``long_name`` and (numbers) ``units`` (:func:`.table.table_attrs`)."""
        import xarray as xr

        rows = [self.rows[k] for k in keys if k in self.rows]
        pnames = sorted({p for r in rows for p in r["point"]})
        mnames = sorted(
            {
                m
                for r in rows
                for m, v in r["metrics"].items()
                if isinstance(v, (int, float, bool)) or v is None
            }
        )
        data = {}
        for p in pnames:
            vals = [r["point"].get(p, np.nan) for r in rows]
            numeric = all(isinstance(v, (int, float)) for v in vals)
            data[p] = ("run", np.array(vals, dtype=float if numeric else object))
            if not numeric:
                data[p] = ("run", np.array([str(v) for v in vals], dtype=object))
        for m in mnames:
            vals = [r["metrics"].get(m) for r in rows]
            data[f"metric.{m}"] = (
                "run",
                np.array([np.nan if v is None else float(v) for v in vals]),
            )
        data["status"] = ("run", np.array([r["status"] for r in rows], dtype=object))
        data["error"] = ("run", np.array([r["error"] for r in rows], dtype=object))
        data["wall_time_s"] = ("run", np.array([r["wall_time_s"] for r in rows], dtype=float))
        data["index"] = ("run", np.array([r["index"] for r in rows], dtype=int))
        columns = {k: (dim, v, table_attrs(k, v)) for k, (dim, v) in data.items()}
        run = np.array([r["key"] for r in rows], dtype=object)
        title = f"anguilliform sweep table ({self.out.name}): one row per finished run"
        ds = xr.Dataset(
            columns,
            coords={"run": ("run", run, table_attrs("run", run))},
            attrs={**cf_global_attributes(title, "sweep"), **(attrs or {})},
        )
        target = self.out / "results.nc"
        with atomic_path(target) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf")
        return target
