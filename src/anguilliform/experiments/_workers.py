"""Worker processes that die with their parent, and SIGINT/SIGTERM as a clean stop.

``sweep`` and ``reproduce`` run their simulations in worker processes, forked from the parent on
Linux and spawned elsewhere (:func:`start_method`). Three rules:

* Only the parent handles Ctrl-C. A terminal sends SIGINT to the whole foreground process group,
  workers included; a worker that raised ``KeyboardInterrupt`` mid-run would print a traceback (or,
  in a simulation that handles SIGINT itself, hand back a partial run that the parent might record).
  So workers ignore SIGINT from their first instruction: they are started while the parent
  ignores it (an ignored signal stays ignored across ``fork`` and ``exec``), and their initializer
  ignores it again. A forked worker would also inherit the parent's SIGTERM handler (the one that
  stops the parent cleanly) and the streams a progress bar put in place of stdout and stderr: an
  at-fork hook, active only while :func:`submit_all` starts workers, restores SIGTERM's default
  (so that ``terminate()`` ends a worker at once, even before its initializer ran) and the
  original streams.
* Workers die with their parent, however it dies. On ``kill -9`` no Python code of the parent runs,
  so the workers must notice themselves: on Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` has the kernel
  kill them the moment the parent goes (even inside a long compiled loop that holds the GIL); elsewhere,
  and as a second line, a daemon thread exits the worker once its parent pid changes. The
  multiprocessing resource tracker then sees its last pipe close and exits too.
* On SIGINT or SIGTERM the parent raises :class:`Interrupted`, kills its workers (their runs are
  lost, every finished run is already on disk), and the command exits ``128 + signal``: 130 for
  SIGINT, 143 for SIGTERM (the shell's convention, so a caller can tell the two apart).

Forking instead of spawning saves each worker the interpreter start and the package's imports
(numba, scipy, xarray: seconds per worker, a large share of the process time of a short sweep;
docs/performance.md, "Batch throughput"). It is safe here because the pool starts
every worker at its first ``submit``, from the main thread, before the executor starts its own
thread, and only when no other thread runs (the progress bars redraw without one): no lock can be
held by another thread at the fork. A worker only runs simulations and returns their results.
macOS and Windows spawn (fork is unsafe or missing there); ``ANGUILLIFORM_START_METHOD``
overrides the choice (``fork`` or ``spawn``).

Each worker also limits BLAS to one thread: the pool runs one worker per core, and a second BLAS
thread per worker would only compete for a busy core (OpenBLAS's threads spin-wait, which slows a
dense eigenvalue problem many times over; docs/performance.md).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from multiprocessing import get_all_start_methods as mp_start_methods
from multiprocessing import get_context
from typing import Any

from threadpoolctl import threadpool_limits

from ..config import ConfigError

__all__ = [
    "Interrupted",
    "as_interrupted",
    "interrupts",
    "limit_blas_threads",
    "pool",
    "start_method",
    "stop_pool",
    "submit_all",
]

_PR_SET_PDEATHSIG = 1  # linux/prctl.h
# read by each BLAS library when it is loaded: covers the libraries a worker loads after start-up
_BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped the work; ``done`` of ``total`` items were finished (and kept)."""

    def __init__(self, signum: int = signal.SIGINT, done: int = 0, total: int = 0) -> None:
        super().__init__(signum, done, total)
        self.signum = int(signum)
        self.done = done
        self.total = total

    @property
    def exit_code(self) -> int:
        return 128 + self.signum

    @property
    def signal_name(self) -> str:
        return signal.Signals(self.signum).name


@contextlib.contextmanager
def interrupts() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Interrupted` in the main thread; later ones are ignored so
    that the cleanup (stopping workers, writing the table) is not itself interrupted."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise Interrupted(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def as_interrupted(exc: KeyboardInterrupt, done: int, total: int) -> Interrupted:
    """The :class:`Interrupted` to raise for ``exc`` (a plain Ctrl-C outside :func:`interrupts`)."""
    return Interrupted(getattr(exc, "signum", signal.SIGINT), done, total)


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(1)


def start_method() -> str:
    """How workers start: ``ANGUILLIFORM_START_METHOD`` if set, else ``fork`` on Linux when this
    process runs no other thread (a thread may hold a lock at the moment of the fork, which the
    worker would then inherit held: e.g. a Jupyter kernel's), and ``spawn`` otherwise."""
    # not forkserver: its workers' parent is the server, which would defeat the parent watch
    methods = [m for m in mp_start_methods() if m in ("fork", "spawn")]
    want = os.environ.get("ANGUILLIFORM_START_METHOD", "").strip()
    if want:
        if want not in methods:
            allowed = ", ".join(methods)
            raise ConfigError(
                f"ANGUILLIFORM_START_METHOD = {want!r}: allowed on this platform: {allowed}"
            )
        return want
    alone = threading.active_count() == 1
    return "fork" if sys.platform.startswith("linux") and "fork" in methods and alone else "spawn"


def _warm_datasets() -> None:
    """Build one tiny xarray dataset here, before the workers are forked.

    xarray imports the optional array libraries it finds installed (``dask.array``: 0.8 s) when it
    builds its first dataset. Every worker builds one per run, and the parent builds the results
    table at the end, so done once here the import is inherited by every worker instead of being
    repeated in each (the 24-point control sweep of docs/performance.md: 0.6 s less wall time).
    """
    import numpy as np
    import xarray as xr

    xr.Dataset({"warm": ("t", np.zeros(1))})


_STARTING = False  # True while submit_all starts workers: the at-fork hook below applies


def _after_fork_in_child() -> None:
    """In a worker forked by :func:`submit_all`: SIGTERM's default action (not the parent's clean
    stop) and the interpreter's own stdout and stderr (not a progress bar's redirection)."""
    if _STARTING:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        sys.stdout, sys.stderr = sys.__stdout__, sys.__stderr__


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


def _worker_init(parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # (SIGTERM: _after_fork_in_child)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    limit_blas_threads()


def limit_blas_threads() -> None:
    """One BLAS thread in this process from now on: the libraries already loaded (numpy's and
    scipy's OpenBLAS, loaded by the imports that unpickled the initializer) through threadpoolctl,
    the ones loaded later through their environment variables."""
    for var in _BLAS_THREAD_VARIABLES:
        os.environ[var] = "1"
    threadpool_limits(limits=1, user_api="blas")


@contextlib.contextmanager
def pool(jobs: int) -> Iterator[ProcessPoolExecutor]:
    """A pool of workers (started by :func:`start_method`) that ignore SIGINT and die with this
    process. Leaving the block by an exception (an interrupt among them) kills the workers instead
    of waiting for their runs."""
    method = start_method()
    if method == "fork":
        _warm_datasets()
    ex = ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=get_context(method),
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )
    try:
        yield ex
    except BaseException:
        stop_pool(ex)
        raise
    ex.shutdown()


def submit_all(
    pool: ProcessPoolExecutor, fn: Callable[..., Any], args: Iterable[tuple]
) -> list[Future]:
    """Submit ``fn(*a)`` for every ``a``; workers are started here, so SIGINT is ignored meanwhile
    (the disposition is inherited across fork and exec: a worker ignores it from its start)."""
    global _STARTING
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    _STARTING = True
    try:
        return [pool.submit(fn, *a) for a in args]
    finally:
        _STARTING = False
        if main:
            signal.signal(signal.SIGINT, signal.SIG_DFL if old is None else old)


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Kill the pool's workers now (their runs are abandoned) and release the pool."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(2)
            if p.is_alive():
                p.kill()
                p.join(2)
