"""Interrupting sweep and reproduce through the CLI: Ctrl-C, SIGTERM, kill -9, then resume."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

# four points of about 2 s each: long enough to interrupt mid-sweep
SPEC = """
base = "control"
design = "grid"
[fixed]
"simulation.t_end" = 6.0
"simulation.stop" = "t_end"
[parameters]
"body.damping" = { values = [20.0, 30.0, 40.0, 50.0] }
"""
CLI = [sys.executable, "-c", "from anguilliform.cli import app; app()"]


def _start(tmp_path: Path) -> subprocess.Popen:
    (tmp_path / "s.toml").write_text(SPEC)
    # a session of its own: the test can signal the whole group, as a terminal's Ctrl-C does
    return subprocess.Popen(
        [*CLI, "sweep", "s.toml", "-o", "out", "-j", "2"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def _journal_lines(tmp_path: Path) -> int:
    """Finished points in the journal (a line torn by kill -9 does not count)."""
    j = tmp_path / "out" / "journal.jsonl"
    n = 0
    for line in j.read_text().splitlines() if j.exists() else []:
        try:
            json.loads(line)
            n += 1
        except json.JSONDecodeError:
            pass
    return n


def _wait_for_first_run(proc: subprocess.Popen, tmp_path: Path) -> list[psutil.Process]:
    """Wait until one point is in the journal; return the sweep's descendants at that moment."""
    deadline = time.monotonic() + 120
    while _journal_lines(tmp_path) < 1:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no point finished within 120 s"
        time.sleep(0.1)
    kids = psutil.Process(proc.pid).children(recursive=True)
    assert len(kids) >= 2  # two workers (and the resource tracker)
    return kids


def _all_gone(procs: list[psutil.Process], timeout: float = 15.0) -> list[psutil.Process]:
    """The processes of ``procs`` still alive after ``timeout`` s (zombies count as gone)."""
    deadline = time.monotonic() + timeout
    while True:
        alive = []
        for p in procs:
            try:
                if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                    alive.append(p)
            except psutil.NoSuchProcess:
                pass
        if not alive or time.monotonic() > deadline:
            return alive
        time.sleep(0.2)


def _resume(tmp_path: Path, done_before: int) -> None:
    r = subprocess.run(
        [*CLI, "sweep", "s.toml", "-o", "out", "-j", "2"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert f"4 points: {4 - done_before} computed now, 4 ok" in r.stdout
    assert _journal_lines(tmp_path) == 4


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupted_sweep_reports_stops_workers_and_resumes(tmp_path, sig, code):
    proc = _start(tmp_path)
    kids = _wait_for_first_run(proc, tmp_path)
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)  # Ctrl-C reaches every process of the terminal's group
    else:
        os.kill(proc.pid, sig)  # `kill -TERM <pid>` reaches the main process only
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr
    done = _journal_lines(tmp_path)
    assert f"interrupted ({sig.name}): {done} of 4 points done" in stderr
    assert "rerun the same command to resume" in stderr
    assert not _all_gone(kids)
    _resume(tmp_path, done)


@pytest.mark.slow
def test_kill_9_leaves_no_process_and_resumes(tmp_path):
    proc = _start(tmp_path)
    kids = _wait_for_first_run(proc, tmp_path)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)
    alive = _all_gone(kids)
    assert not alive, [(p.pid, p.cmdline()) for p in alive]
    _resume(tmp_path, _journal_lines(tmp_path))


@pytest.mark.slow
def test_interrupted_reproduce_reports_stops_workers_and_resumes(tmp_path):
    args = [*CLI, "reproduce", "--quick", "--only", "control,no_damping,no_taper", "-o", "rep"]
    proc = subprocess.Popen(
        [*args, "-j", "2"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    runs = tmp_path / "rep" / "runs"
    deadline = time.monotonic() + 120
    while not (runs.exists() and any(runs.glob("*.nc"))):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no run file within 120 s"
        time.sleep(0.1)
    kids = psutil.Process(proc.pid).children(recursive=True)
    os.killpg(proc.pid, signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert re.search(r"interrupted \(SIGINT\): \d of 3 runs done, kept in rep/runs; rerun", stderr)
    assert not _all_gone(kids)
    r = subprocess.run(
        [*args, "-j", "2"], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr
    assert re.search(r"3 runs: \d computed, [1-3] reused, 0 failed", r.stdout), r.stdout
