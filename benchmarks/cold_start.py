"""CPU time of a first run on an empty JIT cache, in a fresh process, for source trees interleaved.

    python benchmarks/cold_start.py --trees /path/to/main/src src [--rounds 3]
        [--args run control] [--warmup]

Each round runs, for each tree in turn, ``python -m anguilliform ARGS`` (default ``run control``,
the preset's default run, written to a temporary directory) in a new process with
``PYTHONPATH=TREE`` and ``NUMBA_CACHE_DIR`` a new empty directory, then once more on the cache the
first run filled (the warm start). With ``--warmup``, ``anguilliform warmup`` runs first on the
empty cache and both runs then find it warm. Reported: user + system CPU time of each process
(``resource.getrusage(RUSAGE_CHILDREN)``), which a shared machine inflates less than wall time.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time


def _cpu_of(cmd: list[str], env: dict[str, str], cwd: str) -> tuple[float, float]:
    """(CPU s, wall s) of one child process; raises if it fails."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trees", nargs="+", required=True, help="source directories (PYTHONPATH)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--args", nargs="+", default=["run", "control"], help="the CLI command")
    ap.add_argument("--warmup", action="store_true", help="run `anguilliform warmup` first")
    a = ap.parse_args()
    print(f"load before: {os.getloadavg()[0]:.2f}")
    for r in range(a.rounds):
        for tree in a.trees:
            with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as cwd:
                env = {**os.environ, "PYTHONPATH": os.path.abspath(tree), "NUMBA_CACHE_DIR": cache}
                run = [sys.executable, "-m", "anguilliform", *a.args, "-o", "out.nc", "--overwrite"]
                parts = []
                if a.warmup:
                    cpu, wall = _cpu_of([sys.executable, "-m", "anguilliform", "warmup"], env, cwd)
                    parts.append(f"warmup {cpu:6.1f} s CPU ({wall:6.1f} s wall)")
                cpu, wall = _cpu_of(run, env, cwd)
                parts.append(f"first {cpu:6.1f} s CPU ({wall:6.1f} s wall)")
                cpu, wall = _cpu_of(run, env, cwd)
                parts.append(f"second {cpu:5.1f} s CPU ({wall:5.1f} s wall)")
                print(f"round {r + 1} {tree}: " + ", ".join(parts), flush=True)
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
