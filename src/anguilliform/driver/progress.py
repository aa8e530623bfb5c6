"""The one progress bar (rich): of a run over simulated time, and of the runs of a sweep or a
reproduction (:mod:`anguilliform.experiments`)."""

from __future__ import annotations

import math
import time
from typing import Any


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
