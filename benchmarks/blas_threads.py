"""One BLAS thread against the default for `Swimmer.spectrum`'s eigenvalue problem (issue 15).

`python benchmarks/blas_threads.py [--n 100] [--repeats 15] [--busy] [--workers 2]`

Times `np.linalg.eigvals` of the mechanical Jacobian ((2N+4)², the matrix `Swimmer.spectrum`
builds for `method = "auto"`) under `threadpool_limits(1)` and under the library default (one
thread per core), the two interleaved in one process (medians and minima, seconds), and the whole
`Swimmer.spectrum()` call as it now is. ``--busy`` keeps the other core busy with a spinning
process (a sweep's second worker, another job); ``--workers K`` runs the same loop in K spawned
processes at once (a sweep's pool without the limit of its initializer).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np
from threadpoolctl import threadpool_limits

from anguilliform import load_config
from anguilliform.model import Swimmer


def _swimmer(n: int) -> Swimmer:
    return Swimmer.from_config(load_config("prescribed", {"simulation.n_links": n}))


def jacobian(n: int) -> np.ndarray:
    """The matrix `Swimmer.spectrum` hands to eigvals (caught on its way in)."""
    box: list[np.ndarray] = []
    real = np.linalg.eigvals

    def spy(a: np.ndarray) -> np.ndarray:
        box.append(a.copy())
        return real(a)

    np.linalg.eigvals = spy
    try:
        _swimmer(n).spectrum()
    finally:
        np.linalg.eigvals = real
    return box[0]


def timings(n: int, repeats: int) -> dict:
    """eigvals with one BLAS thread and with the default, interleaved; the whole spectrum()."""
    jac, sw = jacobian(n), _swimmer(n)
    default = os.cpu_count() or 1
    out: dict[str, list[float]] = {"one_thread": [], "default_threads": [], "spectrum": []}
    for _ in range(repeats):
        for key, k in (("one_thread", 1), ("default_threads", default)):
            with threadpool_limits(limits=k, user_api="blas"):
                t0 = time.perf_counter()
                np.linalg.eigvals(jac)
                out[key].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        sw.spectrum()
        out["spectrum"].append(time.perf_counter() - t0)
    return {
        k: {"median": statistics.median(v), "min": min(v), "max": max(v)} for k, v in out.items()
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100, help="number of links N")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--busy", action="store_true", help="spin a process on the other core")
    ap.add_argument("--workers", type=int, default=0, help="run in this many processes at once")
    args = ap.parse_args()
    busy = None
    if args.busy:
        busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    load = [os.getloadavg()]
    try:
        if args.workers:
            ctx = get_context("spawn")
            with ProcessPoolExecutor(args.workers, mp_context=ctx) as ex:
                futs = [ex.submit(timings, args.n, args.repeats) for _ in range(args.workers)]
                res: dict | list = [f.result() for f in futs]
        else:
            res = timings(args.n, args.repeats)
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()
    load.append(os.getloadavg())
    print(json.dumps({"argv": sys.argv[1:], "loadavg_before_after": load, "result": res}, indent=1))


if __name__ == "__main__":
    main()
