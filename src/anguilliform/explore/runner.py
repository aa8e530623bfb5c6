"""The explorer's runs: one worker process (:mod:`.worker`), a queue, and a cache by
configuration hash.

A browser session asks for a configuration (:meth:`Runner.request`) and reads the state of its
:class:`Job` (queued, running, done, cancelled, failed, refused) when it polls. A run already in
the cache (``<cache>/<hash>.nc``, the hash of :func:`anguilliform._version.config_hash`: the full
configuration and the package version) is done at once. A session's newer request replaces its
queued one and cancels its running one (SIGINT to the worker: the run stops at its next chunk of
solver steps, the worker stays). One thread reads the worker's replies; nothing else runs
outside the server's own loop.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from .._version import config_hash
from ..config import Config

__all__ = ["Job", "Runner"]

#: Job states after which nothing changes.
FINAL = ("done", "cancelled", "failed", "refused")


@dataclass
class Job:
    """One configuration to run; ``state`` and ``message`` change as the worker works on it."""

    key: str  # the configuration hash (hex)
    config: Config
    toml: Path
    nc: Path
    state: str = "queued"
    message: str = ""
    wall_s: float = 0.0  # the worker's time for the run (s)
    submitted: float = field(default_factory=time.perf_counter)
    owners: set[str] = field(default_factory=set)

    @property
    def finished(self) -> bool:
        return self.state in FINAL


class Runner:
    """The worker, its queue and the cache directory ``cache`` (results and their TOML)."""

    def __init__(self, cache: Path) -> None:
        self.cache = cache
        cache.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        self._queue: list[Job] = []
        self._running: Job | None = None
        self._ready = False
        self._proc: subprocess.Popen[str] | None = None
        self._start_worker()

    # ---- the worker ----------------------------------------------------------------------------

    def _start_worker(self) -> None:
        self._log = open(self.cache / "worker.log", "a")  # the worker's stderr, while it runs
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "anguilliform.explore.worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._log,
            text=True,
            start_new_session=True,  # a terminal's Ctrl-C goes to the server, not to the worker
        )
        self._ready = False
        self._reader = threading.Thread(target=self._read, args=(self._proc.stdout,), daemon=True)
        self._reader.start()

    def _read(self, stream: IO[str] | None) -> None:
        """The worker's replies (its own thread): update the job, start the next one."""
        assert stream is not None
        for line in stream:
            reply = json.loads(line)
            with self._lock:
                if reply["status"] == "ready":
                    self._ready = True
                elif self._running is not None and reply["id"] == self._running.key:
                    job = self._running
                    job.state, job.message = reply["status"], reply.get("message", "")
                    job.wall_s = float(reply.get("wall_s", 0.0))
                    self._running = None
                self._dispatch()
        stream.close()
        with self._lock:  # the worker exited: fail its run, start another worker if in service
            if self._running is not None:
                self._running.state = "failed"
                self._running.message = f"the worker process exited (see {self.cache}/worker.log)"
                self._running = None
            if self._proc is not None:
                self._log.close()
                self._start_worker()

    def _dispatch(self) -> None:
        """Hand the next queued job to the idle worker (with the lock held)."""
        if self._running is not None or not self._ready or not self._queue or self._proc is None:
            return
        job = self._queue.pop(0)
        job.state = "running"
        self._running = job
        assert self._proc.stdin is not None
        line = json.dumps({"id": job.key, "toml": str(job.toml), "nc": str(job.nc)})
        self._proc.stdin.write(line + "\n")
        self._proc.stdin.flush()

    def close(self) -> None:
        """Stop the worker (its stdin closes; a running job is interrupted first)."""
        with self._lock:
            proc, self._proc = self._proc, None
        if proc is None:
            return
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGINT)
        if proc.stdin is not None:
            proc.stdin.close()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        self._reader.join(timeout=10)
        self._log.close()

    # ---- the sessions' requests --------------------------------------------------------------

    def request(self, owner: str, config: Config) -> Job:
        """The job of ``config`` for session ``owner``: from the cache, joined, or queued.

        The owner's other queued job is dropped and its running one cancelled."""
        toml_text = config.to_toml()
        key = config_hash(toml_text)
        nc, toml = self.cache / f"{key[:20]}.nc", self.cache / f"{key[:20]}.toml"
        with self._lock:
            for job in [*self._queue, *([self._running] if self._running else [])]:
                if job.key == key:
                    job.owners.add(owner)
                    return job
            self._drop(owner)
            job = Job(key, config, toml, nc, owners={owner})
            if nc.exists():
                job.state = "done"
                return job
            toml.write_text(toml_text)
            self._queue.append(job)
            self._dispatch()
            return job

    def _drop(self, owner: str) -> None:
        """Forget ``owner``'s queued jobs and cancel its running one (with the lock held)."""
        for job in list(self._queue):
            job.owners.discard(owner)
            if not job.owners:
                self._queue.remove(job)
                job.state = "cancelled"
        run = self._running
        if run is not None and owner in run.owners:
            run.owners.discard(owner)
            if not run.owners and self._proc is not None:
                os.kill(self._proc.pid, signal.SIGINT)

    def forget(self, owner: str) -> None:
        """A session closed: its queued and running jobs are no longer wanted."""
        with self._lock:
            self._drop(owner)
