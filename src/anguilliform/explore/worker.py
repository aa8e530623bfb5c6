"""The explorer's worker process: ``python -m anguilliform.explore.worker``, one run at a time.

It reads one job per line on stdin, a JSON object ``{"id", "toml", "nc"}`` (a configuration file
and the NetCDF file to write), runs :func:`anguilliform.simulate` on it and answers one JSON line
on stdout: ``{"id", "status", "message", "wall_s"}`` with status ``done``, ``cancelled`` (SIGINT
stopped the run), ``failed`` (the simulation failed: its one-line error) or ``refused`` (the
configuration was not accepted).

It is started as a process of its own (not a multiprocessing child), so that
:func:`~anguilliform.simulate` handles SIGINT in it as in the command line: the parent cancels a
run by sending SIGINT, the run stops at its next chunk of solver steps and the worker stays, with
its compiled kernels loaded, for the next job. A SIGINT before the run starts cancels it there; one
between jobs does nothing. The worker ends when its stdin closes (the parent went away).
"""

from __future__ import annotations

import json
import signal
import sys
import time
import warnings
from typing import Any

#: SIGINT came while no run handled it: set between reading a job and its run (the job is then
#: cancelled before it starts), or after a run ended (then it is cleared with the next job: the
#: parent sends SIGINT only for the job it handed over, and the next one only after its reply).
_cancel = {"requested": False}


def _request_cancel(signum: int, frame: Any) -> None:
    _cancel["requested"] = True


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """Run one job; the reply (never raises for a bad configuration or a failed run)."""
    from ..config import ConfigError, load_config
    from ..driver import SimulationError, SimulationInterrupted, simulate

    reply: dict[str, Any] = {"id": job["id"], "message": ""}
    t0 = time.perf_counter()
    try:
        config = load_config(job["toml"])
        if _cancel["requested"]:
            raise SimulationInterrupted("cancelled before it started", 0.0, signal.SIGINT, None)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the page shows the metrics' own notes
            result = simulate(config)
            result.to_netcdf(job["nc"])
        reply["status"] = "done"
    except SimulationInterrupted:
        reply["status"] = "cancelled"
    except SimulationError as exc:
        reply.update(status="failed", message=" ".join(str(exc).split()))
    except (ConfigError, OSError, ValueError) as exc:
        reply.update(status="refused", message=" ".join(str(exc).split()))
    reply["wall_s"] = time.perf_counter() - t0
    return reply


def main() -> None:
    signal.signal(signal.SIGINT, _request_cancel)
    from .. import driver  # noqa: F401 (loaded before "ready": a job starts at once)
    from ..numerics.kernel_cache import drop_stale_kernels

    replies, sys.stdout = sys.stdout, sys.stderr  # stdout carries the replies only
    drop_stale_kernels()
    print(json.dumps({"id": None, "status": "ready"}), file=replies, flush=True)
    for line in sys.stdin:
        if line.strip():
            _cancel["requested"] = False
            print(json.dumps(run_job(json.loads(line))), file=replies, flush=True)


if __name__ == "__main__":
    main()
