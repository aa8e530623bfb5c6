"""How sweep and reproduce start their workers (experiments/_workers.py): fork on Linux, the
signal rules (Ctrl-C, dying with the parent) in a forked worker, and the same results whichever
way a worker starts."""

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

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
        "stdout_real": sys.stdout is sys.__stdout__ and sys.stderr is sys.__stderr__,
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
    for bad in ("thread", "forkserver"):  # forkserver: the server would be the workers' parent
        monkeypatch.setenv("ANGUILLIFORM_START_METHOD", bad)
        with pytest.raises(ValueError, match=rf"ANGUILLIFORM_START_METHOD = '{bad}'.*spawn"):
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
    from anguilliform.driver import ProgressBar

    before = threading.active_count()
    bar = ProgressBar("sweep", 10)
    bar.update(advance=1)
    assert threading.active_count() == before
    bar.close()


# The fork tests run in a fresh interpreter: forking this pytest process, which earlier tests may
# have left with threads, is what the package itself refuses to do (and warns on Python >= 3.12).
_FRESH = r"""
import io, json, os, signal, sys
import numpy as np
from anguilliform.experiments import _workers
from tests.test_workers import _short_run, _worker_report

os.environ.pop("OPENBLAS_NUM_THREADS", None)
out = {"method": _workers.start_method()}
sys.stdout = io.StringIO()  # as a progress bar's redirection of stdout
with _workers.interrupts(), _workers.pool(1) as ex:
    out["parent_sigterm_handled"] = signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, signal.SIG_IGN)
    (rep,) = [f.result(timeout=120) for f in _workers.submit_all(ex, _worker_report, [()])]
    (there,) = [f.result(timeout=120) for f in _workers.submit_all(ex, _short_run, [()])]
sys.stdout = sys.__stdout__
out.update(rep, same_run=bool(np.array_equal(_short_run(), there)), parent=os.getpid())
# the at-fork hook alone, in the window before a worker's initializer runs
signal.signal(signal.SIGTERM, lambda *a: None)
_workers._STARTING = True
pid = os.fork()
if pid == 0:
    os._exit(0 if signal.getsignal(signal.SIGTERM) == signal.SIG_DFL and sys.stdout is sys.__stdout__ else 1)
_workers._STARTING = False
out["hook_child_ok"] = os.waitpid(pid, 0)[1] == 0
print(json.dumps(out))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork is the Linux default")
def test_forked_worker_signals_streams_blas_and_results():
    """In a fresh process (the CLI's case) workers fork. A forked worker ignores SIGINT, has
    SIGTERM's default action (``stop_pool`` terminates workers; the parent's handler would raise
    Interrupted in them), from the fork on (the at-fork hook, before the initializer runs), writes
    to the real stdout and stderr (not the parent's redirected ones), has one BLAS thread, and
    gives the run of this process bit for bit."""
    env = {k: v for k, v in os.environ.items() if k != "ANGUILLIFORM_START_METHOD"}
    r = subprocess.run(
        [sys.executable, "-c", _FRESH],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=Path(__file__).parent.parent,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["method"] == "fork" and out["pid"] != out["parent"]
    assert out["parent_sigterm_handled"]
    assert out["sigint_ignored"] and out["sigterm_default"] and out["stdout_real"]
    assert out["blas_env"] == "1"
    assert out["same_run"] and out["hook_child_ok"]


def test_spawned_worker_result_equals_in_process(monkeypatch):
    """A run in a spawned worker is bit-identical to the same run in this process."""
    monkeypatch.setenv("ANGUILLIFORM_START_METHOD", "spawn")
    here = _short_run()
    with _workers.pool(1) as ex:
        (fut,) = _workers.submit_all(ex, _short_run, [()])
        there = fut.result(timeout=120)
    assert np.array_equal(here, there)


@pytest.mark.parametrize(
    "command", [["sweep", "s.toml", "-o", "out"], ["reproduce", "--quick", "-o", "out"]]
)
def test_bad_start_method_is_one_line_exit_2_before_any_work(tmp_path, monkeypatch, command):
    from typer.testing import CliRunner

    from anguilliform.cli import app

    (tmp_path / "s.toml").write_text(
        'base = "control"\ndesign = "grid"\n[parameters]\n"body.damping" = { values = [40.0, 50.0] }\n'
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ANGUILLIFORM_START_METHOD", "forkserver")
    r = CliRunner().invoke(app, command)
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "ANGUILLIFORM_START_METHOD = 'forkserver'" in lines[0], r.stderr
    assert "fork, spawn" in lines[0] or "spawn" in lines[0]
    assert not (tmp_path / "out").exists()
