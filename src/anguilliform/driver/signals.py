"""SIGINT and SIGTERM turned into a flag that a run checks between segments and chunks of steps."""

from __future__ import annotations

import multiprocessing
import signal
import threading
from typing import Any


class Signals:
    """While active, SIGINT and SIGTERM only set ``signum``; the run checks it between segments and
    between chunks of steps (a signal cannot interrupt compiled code). Installed only in the main
    thread of the main process (sweep and reproduce workers keep their own handling); signals
    that are ignored (SIG_IGN) stay ignored; the previous handlers are restored on exit."""

    def __init__(self, enabled: bool):
        self.signum = 0
        self._old: dict[int, Any] = {}
        self._enabled = (
            enabled
            and threading.current_thread() is threading.main_thread()
            and multiprocessing.parent_process() is None
        )

    def _handle(self, signum: int, frame: Any) -> None:
        self.signum = signum

    def __enter__(self) -> Signals:
        if self._enabled:
            for sig in (signal.SIGINT, signal.SIGTERM):
                old = signal.getsignal(sig)
                if old is not signal.SIG_IGN:
                    self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old if old is not None else signal.SIG_DFL)
