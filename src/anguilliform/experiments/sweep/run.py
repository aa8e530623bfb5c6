"""The sweep engine: check the directory, run every point not yet in the journal on local
processes (a pool rebuilt when a worker dies) or a Dask cluster, record each finished run."""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from ..._io import DirectoryLocked, directory_lock, write_text_atomic
from ..._version import provenance
from ...config import ConfigError
from ...driver import ProgressBar
from .. import _workers
from .journal import Journal
from .point import load_kernels, run_point
from .spec import RANGED, SweepDirectoryError, SweepSpec

__all__ = ["CONNECT_TIMEOUT_S", "GRACE_S", "load_kernels", "run_point", "run_sweep"]

#: Seconds to wait for a Dask scheduler before giving up (a wrong address fails fast).
CONNECT_TIMEOUT_S = 5.0
#: Files a sweep writes into its directory (``--overwrite`` removes exactly these).
_OUTPUTS = ("journal.jsonl", "results.nc", "spec.json", "report.md", "sobol_indices.png")


def _spec_diff(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """Human-readable differences between two ``spec.json`` records (the keys that matter)."""

    def flat(d: dict[str, Any]) -> dict[str, Any]:
        out = {k: d.get(k) for k in ("base", "design", "anguilliform_version")}
        if d.get("design") in RANGED:
            out.update(seed=d.get("seed"), samples=d.get("samples"))
        for section in ("fixed", "parameters"):
            for k, v in (d.get(section) or {}).items():
                out[f"{section}.{json.dumps(k)}"] = v
        if d.get("points_list"):
            out["points"] = d.get("points_list")
        return out

    a, b = flat(old), flat(new)
    return [
        f"{k}: {a.get(k)!r} -> {b.get(k)!r}"
        for k in dict.fromkeys([*a, *b])
        if a.get(k) != b.get(k)
    ]


def _check_directory(out: Path, record: dict[str, Any], overwrite: bool) -> None:
    """Refuse a directory made by another specification (unless overwriting it)."""
    f = out / "spec.json"
    if overwrite or not f.exists():
        return
    try:
        old = json.loads(f.read_text())
    except (OSError, ValueError) as exc:
        raise SweepDirectoryError(
            f"sweep directory {str(out)!r}: spec.json is unreadable ({exc}); use --overwrite to start over"
        ) from None
    if isinstance(old, dict) and old.get("points_sha256") == record["points_sha256"]:
        return
    diffs = _spec_diff(old, record) if isinstance(old, dict) else []
    if not isinstance(old, dict) or "points_sha256" not in old:
        what = "a sweep written without point identities (an older anguilliform)"
    elif diffs:
        shown = "; ".join(diffs[:4]) + ("; ..." if len(diffs) > 4 else "")
        what = f"a sweep of another specification ({shown})"
    else:
        what = f"a sweep whose resolved configurations differ (the base {record['base']!r} changed)"
    raise SweepDirectoryError(
        f"sweep directory {str(out)!r} holds {what}; rerun with --overwrite to discard it and start over, "
        "or choose another output directory"
    )


def _clear(out: Path) -> None:
    """Remove what an earlier sweep wrote into ``out`` (and nothing else)."""
    for name in _OUTPUTS:
        (out / name).unlink(missing_ok=True)
    for png in out.glob("response_*.png"):
        png.unlink()
    runs = out / "runs"
    if runs.is_dir():
        for nc in runs.glob("[0-9][0-9][0-9][0-9][0-9]_*.nc"):
            nc.unlink()
        if not any(runs.iterdir()):
            runs.rmdir()


def _connect(address: str) -> Any:
    from distributed import Client

    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S)
    except Exception as exc:  # OSError (timeout, refused), ValueError (malformed address), ...
        raise ConfigError(
            f"scheduler {address!r}: cannot connect ({exc}); start one with `dask scheduler`, "
            "or leave out --scheduler to run on local processes"
        ) from None


def run_sweep(
    spec: SweepSpec,
    out: Path,
    *,
    jobs: int | None = None,
    scheduler: str | Any | None = None,
    keep_runs: bool = False,
    progress: bool = True,
    runner: Callable[..., dict[str, Any]] = run_point,
    overwrite: bool = False,
) -> dict[str, int]:
    """Run every point not yet in the journal; returns counts {total, done, ok, failed, computed, unsteady}
    (unsteady: ok runs whose metrics are transients, ``steady`` False).

    Raises
    ------
    ConfigError
        Before any work: an invalid point, two equal points, an unreachable scheduler, or (as
        :class:`SweepDirectoryError`) ``out`` holding a sweep of another specification and
        ``overwrite`` false. ``overwrite=True`` removes that sweep's files and starts afresh.
    anguilliform.experiments._workers.Interrupted
        On Ctrl-C or SIGTERM (under :func:`anguilliform.experiments._workers.interrupts`): the workers are
        stopped, every finished run is kept, and ``done``/``total`` say how far the sweep got.
    """
    try:
        points, keys = spec.resolve()
    except ConfigError as exc:
        raise ConfigError(f"sweep {spec.name!r}: {exc}") from None
    record_ = spec.record(keys)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"output directory {str(out)!r}: exists and is not a directory")
    _check_directory(out, record_, overwrite)  # before the lock file: a refusal writes nothing
    if scheduler is None:
        _workers.start_method()  # ANGUILLIFORM_START_METHOD checked before any work
    client = _connect(scheduler) if isinstance(scheduler, str) else scheduler
    try:
        with _locked(out):
            _check_directory(out, record_, overwrite)  # again: another process may have written
            try:
                if overwrite:
                    _clear(out)
                write_text_atomic(out / "spec.json", json.dumps(record_, indent=1, default=str))
            except OSError as exc:
                raise ConfigError(
                    f"output directory {str(out)!r}: cannot write "
                    f"{str(exc.filename or out)!r} ({exc.strerror or exc})"
                ) from None
            return _run(spec, out, points, keys, jobs, client, keep_runs, progress, runner)
    finally:
        if client is not None and client is not scheduler:
            client.close()


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    """Create ``out`` and hold its lock (``out/.lock``) for the sweep: a second process running
    a sweep into the same directory is refused, naming the holder's pid."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = directory_lock(out)
        lock.__enter__()
    except DirectoryLocked as exc:
        raise SweepDirectoryError(
            f"sweep directory {str(out)!r} is in use by another process (pid "
            f"{exc.pid if exc.pid is not None else 'unknown'}, lock {str(exc.path)!r}); wait for "
            "it to finish, or choose another output directory"
        ) from None
    except OSError as exc:
        raise ConfigError(
            f"output directory {str(out)!r}: cannot write "
            f"{str(exc.filename or out)!r} ({exc.strerror or exc})"
        ) from None
    try:
        yield
    finally:
        lock.__exit__(None, None, None)


def _run(spec, out, points, keys, jobs, client, keep_runs, progress, runner) -> dict[str, int]:
    journal = Journal(out)
    prov = provenance()
    hashes = dict(zip(keys, spec.config_hashes(), strict=True))
    rec = spec.record(keys)  # results.nc's attributes: the sweep's provenance (no null in NetCDF)
    attrs = {k: rec[k] for k in (*prov, "points_sha256") if rec.get(k) is not None}
    todo = [
        (i, k, p)
        for i, (k, p) in enumerate(zip(keys, points, strict=True))
        if k not in journal.rows
    ]
    runs_dir = out / "runs"
    if keep_runs:
        runs_dir.mkdir(exist_ok=True)
    bar = _SweepProgress(len(points), len(points) - len(todo)) if progress else None

    def record(i: int, k: str, p: dict[str, Any], res: dict[str, Any]) -> None:
        if k in journal.rows:  # kept already: an interrupt raised as its journal write ended
            return
        journal.add({"key": k, "index": i, "point": p, **res, **prov, "config_hash": hashes[k]})
        if bar:
            bar.update(res["status"] == "ok")

    def args_of(i: int, k: str, p: dict[str, Any]) -> tuple:
        keep = str(runs_dir / f"{i:05d}_{k}.nc") if keep_runs else None
        return spec.base, {**spec.fixed, **p}, keep

    interrupted: KeyboardInterrupt | None = None
    try:
        if client is None and todo and runner is run_point and _workers.start_method() == "fork":
            load_kernels(*args_of(*todo[0])[:2])  # inherited by the forked workers
        if client is not None:
            _run_dask(client, todo, args_of, record, runner)
        else:
            _run_local(
                max(1, jobs or os.cpu_count() or 1),
                todo,
                args_of,
                record,
                runner,
                spec.max_worker_deaths,
            )
    except KeyboardInterrupt as exc:
        interrupted = exc
    finally:
        if bar:
            bar.close()
        journal.write_table(keys, attrs)
    rows = [journal.rows[k] for k in keys if k in journal.rows]
    if interrupted is not None:
        raise _workers.as_interrupted(interrupted, len(rows), len(points)) from None
    return {
        "total": len(points),
        "done": len(rows),
        "ok": sum(r["status"] == "ok" for r in rows),
        "failed": sum(r["status"] != "ok" for r in rows),
        "computed": len(todo),
        "unsteady": sum(r["status"] == "ok" and r["metrics"].get("steady") is False for r in rows),
    }


GRACE_S = 0.5  # on an interrupt, how long finished runs in transit from the workers are awaited


def _run_local(jobs, todo, args_of, record, runner, max_deaths) -> None:
    """Local processes. When a worker dies, the pool is rebuilt; the runs that were in flight are
    retried one at a time, and a run that kills its worker ``max_deaths`` times is marked failed."""
    deaths: dict[str, int] = {}
    queue = list(todo)
    while queue:
        suspects: list[tuple[int, str, dict[str, Any]]] = []
        with _workers.pool(jobs) as pool:
            futs = dict(
                zip(
                    _workers.submit_all(pool, runner, [args_of(*it) for it in queue]),
                    queue,
                    strict=True,
                )
            )
            queue = []
            pending = set(futs)
            harvested: set = set()

            def harvest(
                done: set, futs: dict = futs, suspects: list = suspects, harvested: set = harvested
            ) -> None:
                for f in done:
                    item = futs[f]
                    try:
                        record(*item, f.result())
                    except BrokenProcessPool:
                        suspects.append(item)
                    except Exception as exc:
                        record(
                            *item,
                            {
                                "status": "failed",
                                "error": f"{type(exc).__name__}: {exc}",
                                "metrics": {},
                                "wall_time_s": 0.0,
                            },
                        )
                    harvested.add(f)

            try:
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    harvest(done)
            except KeyboardInterrupt:
                # keep the runs that finished: those of a harvest the interrupt cut short (a
                # wait can return several), and those whose results are still in transit from
                # the workers (a short grace); then stop the pool
                done, _ = wait(set(futs), timeout=GRACE_S)
                harvest(
                    {f for f in done - harvested if not f.cancelled() and f.exception() is None}
                )
                raise
        # isolate the suspects: each alone in a fresh single-worker pool
        for item in suspects:
            k = item[1]
            while True:
                with _workers.pool(1) as solo:
                    (fut,) = _workers.submit_all(solo, runner, [args_of(*item)])
                    try:
                        record(*item, fut.result())
                        break
                    except BrokenProcessPool:
                        deaths[k] = deaths.get(k, 0) + 1
                        if deaths[k] >= max_deaths:
                            record(
                                *item,
                                {
                                    "status": "failed",
                                    "metrics": {},
                                    "wall_time_s": 0.0,
                                    "error": f"worker process died {deaths[k]} times running this point",
                                },
                            )
                            break


def _run_dask(client, todo, args_of, record, runner) -> None:
    """A Dask cluster (a Client). Dask reschedules a task whose worker died and marks it
    KilledWorker after the cluster's allowed failures; that is recorded as the run's failure.
    On an interrupt the outstanding tasks are cancelled."""
    from distributed import as_completed

    futs = {}
    try:
        for item in todo:
            f = client.submit(runner, *args_of(*item), pure=False, key=f"point-{item[1]}")
            futs[f] = item
        for f in as_completed(list(futs)):
            item = futs[f]
            try:
                record(*item, f.result())
            except Exception as exc:
                record(
                    *item,
                    {
                        "status": "failed",
                        "error": f"{type(exc).__name__}: {exc}",
                        "metrics": {},
                        "wall_time_s": 0.0,
                    },
                )
    except BaseException:
        client.cancel(list(futs))
        raise


class _SweepProgress:
    """The sweep's bar: runs done of the total, with the failed count and the rate beside it."""

    def __init__(self, total: int, already: int):
        self.failed = 0
        self.n = 0
        self.bar = ProgressBar(
            "sweep",
            total,
            completed=already,
            columns=("{task.fields[failed]} failed, {task.fields[rate]}",),
            failed=0,
            rate="",
        )

    def update(self, ok: bool) -> None:
        self.n += 1
        self.failed += not ok
        rate = 60 * self.n / max(self.bar.elapsed, 1e-9)
        self.bar.update(advance=1, failed=self.failed, rate=f"{rate:.0f} runs/min")

    def close(self) -> None:
        self.bar.close()
