"""BLAS on one thread where a second one hurts: inside `Swimmer.spectrum`'s eigenvalue
call, and in the worker processes of sweeps and the reproduction. The tests inspect the thread
counts threadpoolctl reports; they time nothing."""

import os

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from anguilliform import load_config
from anguilliform.experiments import _workers
from anguilliform.model import Swimmer


def _blas_threads(info: list[dict] | None = None) -> list[int]:
    return [lib["num_threads"] for lib in (info or threadpool_info()) if lib["user_api"] == "blas"]


def test_spectrum_calls_eigvals_on_one_blas_thread_and_restores_the_count(monkeypatch):
    seen: list[list[int]] = []
    real = np.linalg.eigvals

    def spy(a):
        seen.append(_blas_threads())
        return real(a)

    monkeypatch.setattr(np.linalg, "eigvals", spy)
    sw = Swimmer.from_config(load_config("prescribed", {"simulation.n_links": 8}))
    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        ev = sw.spectrum()
        after = _blas_threads()
    assert len(seen) == 1 and seen[0], "eigvals called once, with a BLAS library loaded"
    assert all(n == 1 for n in seen[0])
    assert after == before
    # the eigenvalues of the mechanical Jacobian (2N + 4 of them): the bending modes are damped
    # (Kelvin-Voigt); the rest are the rigid-body modes, zero up to the finite-difference error
    assert ev.shape == (2 * 8 + 4,)
    bending = np.abs(ev) > 1.0
    assert bending.sum() >= 8 and (ev.real[bending] < 0).all()


def test_pool_workers_run_with_one_blas_thread():
    parent_env = {v: os.environ.get(v) for v in _workers._BLAS_THREAD_VARIABLES}
    parent_threads = _blas_threads()
    with _workers.pool(1) as ex:
        info = ex.submit(threadpool_info).result(timeout=300)
        env = [ex.submit(os.getenv, v).result(timeout=60) for v in parent_env]
    threads = _blas_threads(info)
    assert threads and all(n == 1 for n in threads)
    assert env == ["1"] * len(parent_env)  # for BLAS libraries the worker loads later
    # the parent keeps its own settings
    assert {v: os.environ.get(v) for v in parent_env} == parent_env
    assert _blas_threads() == parent_threads
