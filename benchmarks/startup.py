"""CPU time of the command line's start-up: `python benchmarks/startup.py [--rounds 7] [--json F]`.

Each case is a fresh interpreter (``python -m anguilliform ...``, what the ``anguilliform``
script runs) timed by its CPU time (user + system, from ``os.wait4``), not wall time, because the
machine may be shared. The cases run interleaved, round after round, so that a change of load hits
every case alike; the median over rounds is printed, with two references: a bare interpreter and
``import typer`` (the floor of any typer command line). To compare two trees, run it with each
tree's sources first on the path (``PYTHONPATH=/path/to/tree/src``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

CASES: dict[str, list[str]] = {
    "python -c pass": ["-c", "pass"],
    "python -c 'import typer'": ["-c", "import typer"],
    "anguilliform --version": ["-m", "anguilliform", "--version"],
    "anguilliform --help": ["-m", "anguilliform", "--help"],
    "anguilliform run --help": ["-m", "anguilliform", "run", "--help"],
    "anguilliform animate --help": ["-m", "anguilliform", "animate", "--help"],
    "anguilliform muscle sine --help": ["-m", "anguilliform", "muscle", "sine", "--help"],
}


def cpu_seconds(args: list[str]) -> float:
    """User + system CPU time (s) of ``python args`` in a child process, its output discarded."""
    proc = subprocess.Popen(
        [sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"python {' '.join(args)} exited with {proc.returncode}")
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7, help="interleaved rounds (default 7)")
    ap.add_argument("--json", help="also write the medians (s) to this JSON file")
    a = ap.parse_args()
    for args in CASES.values():  # warm the file cache and the bytecode caches
        cpu_seconds(args)
    times: dict[str, list[float]] = {k: [] for k in CASES}
    for _ in range(a.rounds):
        for name, args in CASES.items():
            times[name].append(cpu_seconds(args))
    medians = {k: statistics.median(v) for k, v in times.items()}
    print(f"CPU time (user + system), median of {a.rounds} interleaved rounds:")
    for name, m in medians.items():
        lo, hi = min(times[name]), max(times[name])
        print(f"  {name:34s} {m:6.3f} s   (range {lo:.3f}-{hi:.3f})")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"rounds": a.rounds, "median_cpu_s": medians}, f, indent=1)


if __name__ == "__main__":
    main()
