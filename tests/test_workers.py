"""How sweep and reproduce start their workers (experiments/_workers.py): fork on Linux, the
signal rules of issue 11 in a forked worker, and the same results whichever way a worker starts."""

import os
import signal
import sys
import threading

import numpy as np
import pytest

from anguilliform import load_config, simulate
from anguilliform.experiments import _workers


def _worker_report() -> dict:
    """What a worker sees: its start method's effect on the signal dispositions."""
    return {
        "pid": os.getpid(),
        "sigint_ignored": signal.getsignal(signal.SIGINT) == signal.SIG_IGN,
        "sigterm_default": signal.getsignal(signal.SIGTERM) == signal.SIG_DFL,
        "blas_env": os.environ.get("OPENBLAS_NUM_THREADS"),
    }


def _short_run() -> np.ndarray:
    cfg = load_config("control", {"simulation.t_end": 1.0, "simulation.stop": "t_end"})
    return simulate(cfg).dataset["phi"].values


def test_start_method_default_and_override(monkeypatch):
    monkeypatch.delenv("ANGUILLIFORM_START_METHOD", raising=False)
    # as in a fresh CLI process: no other thread (earlier tests may leave some in this one)
    monkeypatch.setattr(_workers.threading, "active_count", lambda: 1)
    expected = "fork" if sys.platform.startswith("linux") else "spawn"
    assert _workers.start_method() == expected
    monkeypatch.setenv("ANGUILLIFORM_START_METHOD", "spawn")
    assert _workers.start_method() == "spawn"
    monkeypatch.setenv("ANGUILLIFORM_START_METHOD", "thread")
    with pytest.raises(ValueError, match=r"ANGUILLIFORM_START_METHOD = 'thread'.*spawn"):
        _workers.start_method()


def test_no_fork_while_another_thread_runs(monkeypatch):
    """A thread could hold a lock when the process forks; with one running, workers spawn."""
    monkeypatch.delenv("ANGUILLIFORM_START_METHOD", raising=False)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=True)
    other.start()
    try:
        assert _workers.start_method() == "spawn"
    finally:
        stop.set()
        other.join()
    monkeypatch.setattr(_workers.threading, "active_count", lambda: 1)
    expected = "fork" if sys.platform.startswith("linux") else "spawn"
    assert _workers.start_method() == expected


def test_progress_bar_runs_no_thread():
    """The sweep's and the run's bars redraw on update, without a refresh thread (fork rule)."""
    from anguilliform._io import ProgressBar

    before = threading.active_count()
    bar = ProgressBar("sweep", 10)
    bar.update(advance=1)
    assert threading.active_count() == before
    bar.close()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork is the Linux default")
def test_forked_worker_drops_the_parents_sigterm_handler(monkeypatch):
    """Under ``interrupts()`` the parent's SIGTERM raises Interrupted; a forked worker must not
    inherit that (``stop_pool`` terminates workers with SIGTERM), and must ignore SIGINT."""
    monkeypatch.setenv("ANGUILLIFORM_START_METHOD", "fork")  # whatever threads earlier tests left
    with _workers.interrupts(), _workers.pool(1) as ex:
        assert signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, signal.SIG_IGN)
        (fut,) = _workers.submit_all(ex, _worker_report, [()])
        rep = fut.result(timeout=60)
    assert rep["pid"] != os.getpid()
    assert rep["sigint_ignored"] and rep["sigterm_default"]
    assert rep["blas_env"] == "1"


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_worker_results_equal_in_process(monkeypatch, method):
    """A run in a worker, forked or spawned, is bit-identical to the same run in this process."""
    if method not in _workers.mp_start_methods():
        pytest.skip(f"{method} not available")
    monkeypatch.setenv("ANGUILLIFORM_START_METHOD", method)
    here = _short_run()
    with _workers.pool(1) as ex:
        (fut,) = _workers.submit_all(ex, _short_run, [()])
        there = fut.result(timeout=120)
    assert np.array_equal(here, there)
