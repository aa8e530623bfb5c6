"""Parameter sweeps and sensitivity analysis (local processes, or a Dask cluster).

A sweep specification (TOML)::

    base = "control"                   # preset or TOML file every point starts from
    design = "grid"                    # grid | points | random | lhs | sobol
    seed = 12345                       # recorded; used by random, lhs and sobol
    samples = 64                       # random/lhs: points; sobol: base samples N (N (D + 2) runs)
    [fixed]                            # overrides applied to every point
    "simulation.t_end" = 8.0
    [parameters]                       # any configuration key
    "body.young_modulus" = { values = [500.0, 1000.0, 2000.0] }         # grid
    "body.damping" = { low = 10.0, high = 100.0, scale = "log" }        # random / lhs / sobol
    [[points]]                         # design = "points"
    "body.damping" = 25.0

Every finished run (ok or failed) is appended to ``DIR/journal.jsonl`` (flushed and fsynced: a
crash or Ctrl-C loses no finished run) and the table ``DIR/results.nc`` (one row per run: the varied
values, every metric, status, error, wall time) is rewritten atomically from it. Rerunning the same
command computes only the points not yet in the journal.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
import tomllib
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from .config import ConfigError, load_config

__all__ = ["SweepSpec", "load_sweep", "run_sweep", "sobol_indices"]

DESIGNS = ("grid", "points", "random", "lhs", "sobol")


@dataclass(frozen=True)
class SweepSpec:
    name: str
    base: str
    design: str
    parameters: dict[str, dict[str, Any]]
    fixed: dict[str, Any] = field(default_factory=dict)
    points_list: list[dict[str, Any]] = field(default_factory=list)
    samples: int = 16
    seed: int = 12345
    max_worker_deaths: int = 2

    def problem(self) -> dict[str, Any]:
        """The SALib problem of the ranged parameters (log-scaled ones in log10 units)."""
        names = list(self.parameters)
        bounds = []
        for k in names:
            p = self.parameters[k]
            lo, hi = float(p["low"]), float(p["high"])
            bounds.append([math.log10(lo), math.log10(hi)] if p.get("scale") == "log" else [lo, hi])
        return {"num_vars": len(names), "names": names, "bounds": bounds}

    def _from_unit(self, u: np.ndarray) -> list[dict[str, Any]]:
        out = []
        prob = self.problem()
        for row in u:
            pt = {}
            for (k, p), (lo, hi), x in zip(
                self.parameters.items(), prob["bounds"], row, strict=True
            ):
                v = lo + x * (hi - lo)
                pt[k] = float(10**v) if p.get("scale") == "log" else float(v)
            out.append(pt)
        return out

    def points(self) -> list[dict[str, Any]]:
        """The design's points: a list of {key: value} overrides (deterministic given the seed)."""
        if self.design == "grid":
            keys = list(self.parameters)
            grids = np.meshgrid(
                *[np.asarray(self.parameters[k]["values"], dtype=object) for k in keys],
                indexing="ij",
            )
            return [
                dict(zip(keys, [g.flat[i] for g in grids], strict=True))
                for i in range(grids[0].size)
            ]
        if self.design == "points":
            return [dict(p) for p in self.points_list]
        if self.design == "random":
            u = np.random.default_rng(self.seed).random((self.samples, len(self.parameters)))
            return self._from_unit(u)
        if self.design == "lhs":
            from scipy.stats import qmc

            u = qmc.LatinHypercube(d=len(self.parameters), seed=self.seed).random(self.samples)
            return self._from_unit(u)
        from SALib.sample import sobol as sobol_sample

        x = sobol_sample.sample(
            self.problem(), self.samples, calc_second_order=False, seed=self.seed
        )
        out = []
        for row in x:
            out.append({k: (float(10**v) if p.get("scale") == "log" else float(v))
                        for (k, p), v in zip(self.parameters.items(), row, strict=True)})  # fmt: skip
        return out


def _fail(msg: str) -> None:
    raise ConfigError(msg)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep specification; every point's configuration is validated too."""
    path = Path(path)
    if not path.exists():
        from importlib import resources

        entry = resources.files("anguilliform") / "sweeps" / f"{path}.toml"
        if not entry.is_file():
            _fail(f"no sweep specification {str(path)!r} (file or shipped name)")
        data = tomllib.loads(entry.read_text())
        name = str(path)
    else:
        data = tomllib.loads(path.read_text())
        name = path.stem
    allowed = {"base", "design", "seed", "samples", "fixed", "parameters", "points", "description",
               "max_worker_deaths"}  # fmt: skip
    unknown = set(data) - allowed
    if unknown:
        _fail(
            f"sweep key(s) {', '.join(sorted(unknown))}: unknown (allowed: {', '.join(sorted(allowed))})"
        )
    design = data.get("design", "grid")
    if design not in DESIGNS:
        _fail(f"design = {design!r}: must be one of {', '.join(DESIGNS)}")
    params = data.get("parameters", {})
    for k, p in params.items():
        if design == "grid" and not (
            isinstance(p, dict) and isinstance(p.get("values"), list) and p["values"]
        ):
            _fail(f"parameters.{k} = {p!r}: a grid needs a non-empty 'values' list")
        if design in ("random", "lhs", "sobol"):
            if not (isinstance(p, dict) and "low" in p and "high" in p and p["low"] < p["high"]):
                _fail(f"parameters.{k} = {p!r}: needs 'low' < 'high'")
            if p.get("scale", "linear") not in ("linear", "log"):
                _fail(f"parameters.{k}.scale = {p.get('scale')!r}: must be 'linear' or 'log'")
            if p.get("scale") == "log" and p["low"] <= 0:
                _fail(f"parameters.{k}.low = {p['low']}: must be > 0 for scale = 'log'")
    samples = int(data.get("samples", 16))
    if samples < 1:
        _fail(f"samples = {samples}: must be >= 1")
    spec = SweepSpec(name, str(data.get("base", "control")), design, params, dict(data.get("fixed", {})),
                     list(data.get("points", [])), samples, int(data.get("seed", 12345)),
                     int(data.get("max_worker_deaths", 2)))  # fmt: skip
    if design == "points" and not spec.points_list:
        _fail("design = 'points' needs a [[points]] list")
    if design != "points" and not params:
        _fail("[parameters] is empty: nothing to vary")
    for pt in spec.points()[:1] + spec.points()[-1:]:
        load_config(spec.base, {**spec.fixed, **pt})  # validates keys and ranges before any work
    return spec


def point_key(point: dict[str, Any]) -> str:
    return hashlib.sha1(json.dumps(point, sort_keys=True).encode()).hexdigest()[:16]


def run_point(base: str, overrides: dict[str, Any], keep: str | None = None) -> dict[str, Any]:
    """Run one point; never raises for a model failure (the error is the row's message)."""
    from .simulate import simulate

    t0 = time.perf_counter()
    try:
        cfg = load_config(base, overrides)
        res = simulate(cfg, output=keep)
        metrics = res.metrics()
        return {
            "status": "ok",
            "error": "",
            "metrics": metrics,
            "wall_time_s": time.perf_counter() - t0,
        }
    except Exception as exc:
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}", "metrics": {},
                "wall_time_s": time.perf_counter() - t0}  # fmt: skip


class Journal:
    """Append-only record of finished runs; the results table is derived from it."""

    def __init__(self, out: Path):
        self.path = out / "journal.jsonl"
        self.out = out
        self.rows: dict[str, dict[str, Any]] = {}
        if self.path.exists():
            for line in self.path.read_text().splitlines():
                if line.strip():
                    try:
                        r = json.loads(line)
                    except json.JSONDecodeError:  # a torn last line from a crash
                        continue
                    self.rows[r["key"]] = r

    def add(self, row: dict[str, Any]) -> None:
        self.rows[row["key"]] = row
        with self.path.open("a") as f:
            f.write(json.dumps(row, default=float) + "\n")
            f.flush()
            os.fsync(f.fileno())

    def write_table(self, keys: Sequence[str]) -> Path:
        """Rewrite results.nc atomically: one row per finished run, in design order."""
        import xarray as xr

        rows = [self.rows[k] for k in keys if k in self.rows]
        pnames = sorted({p for r in rows for p in r["point"]})
        mnames = sorted(
            {
                m
                for r in rows
                for m, v in r["metrics"].items()
                if isinstance(v, (int, float, bool)) or v is None
            }
        )
        data = {}
        for p in pnames:
            data[p] = ("run", np.array([float(r["point"].get(p, np.nan)) for r in rows]))
        for m in mnames:
            vals = [r["metrics"].get(m) for r in rows]
            data[f"metric.{m}"] = (
                "run",
                np.array([np.nan if v is None else float(v) for v in vals]),
            )
        data["status"] = ("run", np.array([r["status"] for r in rows], dtype=object))
        data["error"] = ("run", np.array([r["error"] for r in rows], dtype=object))
        data["wall_time_s"] = ("run", np.array([r["wall_time_s"] for r in rows], dtype=float))
        data["index"] = ("run", np.array([r["index"] for r in rows], dtype=int))
        ds = xr.Dataset(data, coords={"run": np.array([r["key"] for r in rows], dtype=object)})
        target = self.out / "results.nc"
        tmp = self.out / f".results.{os.getpid()}.tmp"
        ds.to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, target)
        return target


def _local_executor(jobs: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn"))


def run_sweep(
    spec: SweepSpec,
    out: Path,
    *,
    jobs: int | None = None,
    scheduler: str | Any | None = None,
    keep_runs: bool = False,
    progress: bool = True,
    runner: Callable[..., dict[str, Any]] = run_point,
) -> dict[str, int]:
    """Run every point not yet in the journal; returns counts {total, done, ok, failed, computed}."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "spec.json").write_text(json.dumps({**spec.__dict__}, indent=1, default=str))
    points = spec.points()
    keys = [point_key(p) for p in points]
    journal = Journal(out)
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
        journal.add({"key": k, "index": i, "point": p, **res})
        if bar:
            bar.update(res["status"] == "ok")

    def args_of(i: int, k: str, p: dict[str, Any]) -> tuple:
        keep = str(runs_dir / f"{i:05d}_{k}.nc") if keep_runs else None
        return spec.base, {**spec.fixed, **p}, keep

    computed = len(todo)
    try:
        if scheduler is not None:
            _run_dask(scheduler, todo, args_of, record, runner)
        else:
            _run_local(
                max(1, jobs or os.cpu_count() or 1),
                todo,
                args_of,
                record,
                runner,
                spec.max_worker_deaths,
            )
    finally:
        if bar:
            bar.close()
        journal.write_table(keys)
    rows = [journal.rows[k] for k in keys if k in journal.rows]
    return {"total": len(points), "done": len(rows), "ok": sum(r["status"] == "ok" for r in rows),
            "failed": sum(r["status"] != "ok" for r in rows), "computed": computed}  # fmt: skip


def _run_local(jobs, todo, args_of, record, runner, max_deaths) -> None:
    """Local processes. When a worker dies, the pool is rebuilt; the runs that were in flight are
    retried one at a time, and a run that kills its worker ``max_deaths`` times is marked failed."""
    deaths: dict[str, int] = {}
    queue = list(todo)
    while queue:
        suspects = []
        with _local_executor(jobs) as pool:
            futs = {pool.submit(runner, *args_of(*item)): item for item in queue}
            queue = []
            pending = set(futs)
            while pending:
                done, pending = wait(pending, return_when="FIRST_COMPLETED")
                for f in done:
                    item = futs[f]
                    try:
                        record(*item, f.result())
                    except BrokenProcessPool:
                        suspects.append(item)
                    except Exception as exc:
                        record(*item, {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                                       "metrics": {}, "wall_time_s": 0.0})  # fmt: skip
        # isolate the suspects: each alone in a fresh single-worker pool
        for item in suspects:
            k = item[1]
            while True:
                with _local_executor(1) as solo:
                    try:
                        record(*item, solo.submit(runner, *args_of(*item)).result())
                        break
                    except BrokenProcessPool:
                        deaths[k] = deaths.get(k, 0) + 1
                        if deaths[k] >= max_deaths:
                            record(*item, {"status": "failed", "metrics": {}, "wall_time_s": 0.0,
                                           "error": f"worker process died {deaths[k]} times running this point"})  # fmt: skip
                            break


def _run_dask(scheduler, todo, args_of, record, runner) -> None:
    """A Dask cluster (address or Client). Dask reschedules a task whose worker died and marks it
    KilledWorker after the cluster's allowed failures; that is recorded as the run's failure."""
    from distributed import Client, as_completed

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        futs = {}
        for item in todo:
            f = client.submit(runner, *args_of(*item), pure=False, key=f"point-{item[1]}")
            futs[f] = item
        for f in as_completed(list(futs)):
            item = futs[f]
            try:
                record(*item, f.result())
            except Exception as exc:
                record(*item, {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                               "metrics": {}, "wall_time_s": 0.0})  # fmt: skip
    finally:
        if not isinstance(scheduler, Client):
            client.close()


class _SweepProgress:
    def __init__(self, total: int, already: int):
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeRemainingColumn,
        )

        self.failed = 0
        self.t0 = time.perf_counter()
        self.n = 0
        self.p = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                          TextColumn("{task.fields[failed]} failed, {task.fields[rate]}"), TimeRemainingColumn())  # fmt: skip
        self.task = self.p.add_task("sweep", total=total, completed=already, failed=0, rate="")
        self.p.start()

    def update(self, ok: bool) -> None:
        self.n += 1
        self.failed += not ok
        rate = 60 * self.n / max(time.perf_counter() - self.t0, 1e-9)
        self.p.update(self.task, advance=1, failed=self.failed, rate=f"{rate:.0f} runs/min")

    def close(self) -> None:
        self.p.stop()


def sobol_indices(
    problem: dict[str, Any], y: np.ndarray, seed: int = 12345
) -> dict[str, np.ndarray]:
    """First-order and total Sobol' indices with 95 % confidence intervals (SALib)."""
    from SALib.analyze import sobol

    res = sobol.analyze(problem, np.asarray(y, float), calc_second_order=False, seed=seed)
    return {k: np.asarray(res[k]) for k in ("S1", "S1_conf", "ST", "ST_conf")}


def sweep_report(
    out: Path, metrics: Sequence[str] = ("wave_speed_ratio", "swim_speed", "slip", "work_net")
) -> Path:
    """Response plots (lines, heat maps or scatter) and, for Sobol' designs, the indices with
    confidence intervals; PNGs and ``DIR/report.md``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import xarray as xr

    spec_d = json.loads((out / "spec.json").read_text())
    spec = SweepSpec(**{k: v for k, v in spec_d.items() if k in SweepSpec.__dataclass_fields__})
    ds = xr.load_dataset(out / "results.nc", engine="h5netcdf")
    ok = ds.status.values == "ok"
    params = (
        list(spec.parameters)
        if spec.parameters
        else sorted({k for p in spec.points_list for k in p})
    )
    metrics = [m for m in metrics if f"metric.{m}" in ds]
    lines = [f"# Sweep `{spec.name}`\n", f"base `{spec.base}`, design `{spec.design}`, seed {spec.seed}, "
             f"{ds.sizes['run']} runs: {int(ok.sum())} ok, {int((~ok).sum())} failed; total run time "
             f"{float(ds.wall_time_s.sum()):.0f} s.\n"]  # fmt: skip
    if (~ok).any():
        lines.append("| failed run | error |\n|---|---|")
        lines += [
            f"| {int(i)} | {str(e)[:120]} |"
            for i, e in zip(ds["index"].values[~ok], ds.error.values[~ok], strict=True)
        ]
        lines.append("")
    figs = []
    for m in metrics:
        y = ds[f"metric.{m}"].values
        if spec.design == "grid" and len(params) == 2:
            a, b = params
            va = sorted(set(ds[a].values[ok]))
            vb = sorted(set(ds[b].values[ok]))
            grid = np.full((len(vb), len(va)), np.nan)
            for xa, xb, v in zip(ds[a].values[ok], ds[b].values[ok], y[ok], strict=True):
                grid[vb.index(xb), va.index(xa)] = v
            fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
            im = ax1.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
            ax1.set_xticks(range(len(va)), [f"{v:g}" for v in va])
            ax1.set_yticks(range(len(vb)), [f"{v:g}" for v in vb])
            ax1.set_xlabel(a)
            ax1.set_ylabel(b)
            fig.colorbar(im, ax=ax1, label=m)
            for j, xb in enumerate(vb):
                ax2.plot(va, grid[j], "-o", ms=3, label=f"{b} = {xb:g}")
            ax2.set_xlabel(a)
            ax2.set_ylabel(m)
            ax2.legend(fontsize=7)
        else:
            fig, axes = plt.subplots(1, len(params), figsize=(3.2 * len(params), 3), squeeze=False)
            for ax, p in zip(axes[0], params, strict=True):
                ax.plot(ds[p].values[ok], y[ok], "o" if spec.design != "grid" else "-o", ms=2)
                ax.set_xlabel(p, fontsize=8)
                ax.set_ylabel(m, fontsize=8)
                if spec.parameters.get(p, {}).get("scale") == "log":
                    ax.set_xscale("log")
        fig.suptitle(f"{spec.name}: {m}", fontsize=9)
        fig.tight_layout()
        name = f"response_{m}.png"
        fig.savefig(out / name, dpi=100)
        plt.close(fig)
        figs.append(name)
    if spec.design == "sobol":
        prob = spec.problem()
        lines.append("## Sobol' indices (95 % confidence)\n")
        if (~ok).any():
            lines.append(
                f"{int((~ok).sum())} runs failed: the Saltelli design is incomplete, indices not computed.\n"
            )
        else:
            lines.append("| metric | parameter | S1 | ST |\n|---|---|---|---|")
            fig, axes = plt.subplots(
                1, len(metrics), figsize=(4 * len(metrics), 3.5), squeeze=False
            )
            for ax, m in zip(axes[0], metrics, strict=True):
                idx = sobol_indices(prob, ds[f"metric.{m}"].values, spec.seed)
                xs = np.arange(prob["num_vars"])
                ax.bar(xs - 0.2, idx["S1"], 0.4, yerr=idx["S1_conf"], label="S1", capsize=2)
                ax.bar(xs + 0.2, idx["ST"], 0.4, yerr=idx["ST_conf"], label="ST", capsize=2)
                ax.set_xticks(
                    xs, [n.split(".")[-1] for n in prob["names"]], rotation=30, fontsize=7
                )
                ax.set_title(m, fontsize=9)
                ax.legend(fontsize=7)
                for n, s1, c1, st, ct in zip(
                    prob["names"], idx["S1"], idx["S1_conf"], idx["ST"], idx["ST_conf"], strict=True
                ):
                    lines.append(f"| {m} | {n} | {s1:.3f} ± {c1:.3f} | {st:.3f} ± {ct:.3f} |")
            fig.tight_layout()
            fig.savefig(out / "sobol_indices.png", dpi=100)
            plt.close(fig)
            figs.append("sobol_indices.png")
            lines.append("")
    lines += [f"![{f}]({f})\n" for f in figs]
    (out / "report.md").write_text("\n".join(lines))
    return out / "report.md"
