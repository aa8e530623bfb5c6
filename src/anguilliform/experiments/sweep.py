"""Parameter sweeps and sensitivity analysis (local processes, or a Dask cluster).

The specification format (every key, its type, default and allowed values) is in docs/sweeps.md;
:class:`SweepFile` validates it. In short::

    base = "control"                   # preset or TOML file every point starts from
    design = "grid"                    # grid | points | random | lhs | sobol
    seed = 12345                       # used by random, lhs and sobol
    samples = 64                       # random/lhs: points; sobol: base samples N (N (D + 2) runs)
    [fixed]                            # overrides applied to every point
    "simulation.t_end" = 8.0
    [parameters]                       # any configuration key
    "body.young_modulus" = { values = [500.0, 1000.0, 2000.0] }         # grid
    "body.damping" = { low = 10.0, high = 100.0, scale = "log" }        # random / lhs / sobol
    [[points]]                         # design = "points"
    "body.damping" = 25.0

**Identity.** A point is identified by its fully resolved configuration (the base preset with
``[fixed]`` and the point applied, as the TOML stored in every result file) and the package version:
its key is a hash of both. A directory records the ordered list of its points' keys in ``spec.json``;
a specification whose points differ from it (another base, ``[fixed]``, design, version, ...) is
refused unless ``overwrite=True`` starts the directory afresh.

Every finished run (ok or failed) is appended to ``DIR/journal.jsonl`` (flushed and fsynced: a
crash or Ctrl-C loses no finished run) and the table ``DIR/results.nc`` (one row per run: the varied
values, every metric, status, error, wall time) is rewritten atomically from it. Rerunning the same
command computes only the points not yet in the journal.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import time
import tomllib
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .._version import __version__
from ..config import ConfigError, load_config
from . import _workers

__all__ = [
    "SweepDirectoryError",
    "SweepFile",
    "SweepParameter",
    "SweepSpec",
    "load_sweep",
    "run_sweep",
    "sobol_indices",
]

log = logging.getLogger(__name__)

DESIGNS = ("grid", "points", "random", "lhs", "sobol")
RANGED = ("random", "lhs", "sobol")
#: Seconds to wait for a Dask scheduler before giving up (a wrong address fails fast).
CONNECT_TIMEOUT_S = 5.0
#: Files a sweep writes into its directory (``--overwrite`` removes exactly these).
_OUTPUTS = ("journal.jsonl", "results.nc", "spec.json", "report.md", "sobol_indices.png")


class SweepDirectoryError(ConfigError):
    """The output directory holds a sweep of another specification."""


class SweepParameter(BaseModel):
    """One varied key: ``values`` (grid) or ``low``, ``high``, ``scale`` (random, lhs, sobol)."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True)

    values: list[Any] | None = Field(None, min_length=1, description="grid values, each once")
    low: float | None = Field(None, description="lower bound (finite; > 0 for scale = 'log')")
    high: float | None = Field(None, description="upper bound (finite, > low)")
    scale: Literal["linear", "log"] = Field("linear", description="sample uniformly in x or log x")


def _flatten(table: Any, where: str, leaf: Callable[[Any], bool]) -> Any:
    """``{"body": {"damping": x}}`` (an unquoted dotted TOML key) -> ``{"body.damping": x}``."""
    if not isinstance(table, dict):
        return table
    out: dict[str, Any] = {}
    for k, v in table.items():
        section = "." not in k and isinstance(v, dict) and bool(v) and not leaf(v)
        for name, value in v.items() if section else [(k, v)]:
            name = f"{k}.{name}" if section else name
            if name in out:
                raise ValueError(f"{where}.{json.dumps(name)}: given twice")
            out[name] = value
    return out


def _is_parameter(v: Any) -> bool:
    return isinstance(v, dict) and bool(set(v) & set(SweepParameter.model_fields))


class SweepFile(BaseModel):
    """A sweep specification as read from TOML (docs/sweeps.md); validated on construction."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True)

    description: str = Field("", description="one line, shown in the report")
    base: str = Field("control", description="preset name or configuration TOML file")
    design: Literal["grid", "points", "random", "lhs", "sobol"] = Field(
        "grid", description="how the points are chosen"
    )
    seed: int = Field(12345, ge=0, le=2**63 - 1, description="seed of random, lhs and sobol")
    samples: int = Field(
        16, ge=1, le=1_000_000, description="random/lhs: points; sobol: base samples N (2^m)"
    )
    max_worker_deaths: int = Field(
        2, ge=1, le=100, description="a point that kills its worker this often is marked failed"
    )
    fixed: dict[str, Any] = Field(default_factory=dict, description="overrides of every point")
    parameters: dict[str, SweepParameter] = Field(default_factory=dict)
    points: list[dict[str, Any]] = Field(default_factory=list, description="design = 'points'")

    @model_validator(mode="before")
    @classmethod
    def _dotted(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        data = dict(data)
        if "fixed" in data:
            data["fixed"] = _flatten(data["fixed"], "fixed", lambda v: False)
        if "parameters" in data:
            data["parameters"] = _flatten(data["parameters"], "parameters", _is_parameter)
        if isinstance(data.get("points"), list):
            data["points"] = [
                _flatten(p, f"points[{i}]", lambda v: False) for i, p in enumerate(data["points"])
            ]
        return data

    @model_validator(mode="after")
    def _checks(self) -> SweepFile:
        d = self.design
        for k, p in self.parameters.items():
            where = f"parameters.{json.dumps(k)}"
            if d == "grid":
                if p.values is None or p.low is not None or p.high is not None:
                    raise ValueError(
                        f"{where} = {_show(p)}: design = 'grid' needs {{ values = [...] }} only"
                    )
                for i, v in enumerate(p.values):
                    if not isinstance(v, (bool, int, float, str)):
                        raise ValueError(
                            f"{where}.values[{i}] = {v!r}: must be a number, string or boolean"
                        )
                twice = [v for i, v in enumerate(p.values) if v in p.values[:i]]
                if twice:
                    raise ValueError(
                        f"{where}.values = {p.values}: {twice[0]!r} given twice (each grid value once)"
                    )
            elif d in RANGED:
                if p.values is not None or p.low is None or p.high is None:
                    raise ValueError(
                        f"{where} = {_show(p)}: design = {d!r} needs {{ low = ..., high = ... }}"
                    )
                for name, v in (("low", p.low), ("high", p.high)):
                    if not math.isfinite(v):
                        raise ValueError(f"{where}.{name} = {v}: must be a finite number")
                if not p.low < p.high:
                    raise ValueError(f"{where}: low = {p.low}, high = {p.high}: need low < high")
                if p.scale == "log" and p.low <= 0:
                    raise ValueError(f"{where}.low = {p.low}: must be > 0 for scale = 'log'")
        if d == "points":
            if not self.points:
                raise ValueError("design = 'points' needs a [[points]] list")
            if self.parameters:
                raise ValueError(
                    f"[parameters] ({', '.join(self.parameters)}): not used by design = 'points'; "
                    "give the values in each [[points]] table"
                )
            for i, pt in enumerate(self.points):
                if not pt:
                    raise ValueError(f"points[{i}] is empty: give at least one key")
        else:
            if not self.parameters:
                raise ValueError("[parameters] is empty: nothing to vary")
            if self.points:
                raise ValueError(f"[[points]]: only used by design = 'points' (design = {d!r})")
        if d == "sobol" and self.samples & (self.samples - 1):
            raise ValueError(
                f"samples = {self.samples}: must be a power of 2 for design = 'sobol' "
                "(e.g. 64, 128, 256)"
            )
        varied = set(self.parameters) | {k for pt in self.points for k in pt}
        both = sorted(varied & set(self.fixed))
        if both:
            where = "[parameters]" if self.parameters else "[[points]]"
            raise ValueError(
                f"{', '.join(map(repr, both))}: given both in [fixed] and in {where}; "
                "give each key in one place"
            )
        return self


def _show(p: SweepParameter) -> str:
    return (
        "{ " + ", ".join(f"{k} = {v!r}" for k, v in p.model_dump(exclude_none=True).items()) + " }"
    )


def _format_errors(exc: ValidationError) -> str:
    parts = []
    for e in exc.errors():
        loc = [
            str(x)
            for x in e["loc"]
            if not str(x).startswith("function-")  # a validator's own step, not a key
        ]
        key = loc[0] if loc else ""
        for x in loc[1:]:
            key += f".{json.dumps(x)}" if "." in x else f".{x}"
        if e["type"] == "value_error":
            parts.append(str(e["msg"]).removeprefix("Value error, "))
        elif e["type"] == "extra_forbidden":
            model = SweepParameter if len(loc) > 1 else SweepFile
            parts.append(f"{key}: unknown key (allowed: {', '.join(model.model_fields)})")
        else:
            parts.append(f"{key} = {e.get('input')!r}: {str(e['msg']).lower()}")
    return "; ".join(dict.fromkeys(parts))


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
    description: str = ""
    # keys with this prefix are coordinates of a design that a custom runner interprets (the
    # readings search: "reading."), not configuration keys: they are not validated against the
    # configuration but are part of the point's identity. None for sweeps read from TOML.
    meta_prefix: str | None = None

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

    def resolve(self) -> tuple[list[dict[str, Any]], list[str]]:
        """The points and their keys; raises ConfigError for an invalid point or two equal ones."""
        return self._resolved

    @cached_property
    def _resolved(self) -> tuple[list[dict[str, Any]], list[str]]:
        points = self.points()
        keys: list[str] = []
        seen: dict[str, int] = {}
        pre = self.meta_prefix
        for i, pt in enumerate(points):
            meta = {k: v for k, v in pt.items() if pre and k.startswith(pre)}
            conf = {k: v for k, v in pt.items() if k not in meta}
            try:
                cfg = load_config(self.base, {**self.fixed, **conf})
            except ConfigError as exc:
                msg = str(exc).removeprefix("invalid configuration:\n  ").replace("\n  ", "; ")
                raise ConfigError(f"point {i} {pt}: {msg}") from None
            k = point_key(cfg.to_toml() + (json.dumps(meta, sort_keys=True) if meta else ""))
            if k in seen:
                raise ConfigError(
                    f"points {seen[k]} {points[seen[k]]} and {i} {pt} are the "
                    "same configuration; every point must differ"
                )
            seen[k] = i
            keys.append(k)
        return points, keys

    def record(self, keys: Sequence[str]) -> dict[str, Any]:
        """What ``spec.json`` holds: the specification and the identity of its points."""
        return {**{f.name: getattr(self, f.name) for f in fields(self)}, "anguilliform_version": __version__,
                "points_sha256": _digest(keys), "n_points": len(keys)}  # fmt: skip


def point_key(config_toml: str, version: str = __version__) -> str:
    """A point's identity: a hash of its resolved configuration (TOML) and the package version."""
    return hashlib.sha256(f"anguilliform {version}\n{config_toml}".encode()).hexdigest()[:20]


def _digest(keys: Sequence[str]) -> str:
    return hashlib.sha256("\n".join(keys).encode()).hexdigest()


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep specification; every point's configuration is validated too.

    Raises
    ------
    ConfigError
        Naming the file, the key, its value and what is allowed.
    """
    path = Path(path)
    if path.is_file():
        source, name = path, path.stem
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"{path}: cannot read ({exc})") from None
    else:
        from importlib import resources

        entry = resources.files("anguilliform") / "sweeps" / f"{path}.toml"
        if not entry.is_file():
            raise ConfigError(f"no sweep specification {str(path)!r} (file or shipped name)")
        source, name, text = Path(f"{path}.toml"), str(path), entry.read_text()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: invalid TOML: {exc}") from None
    try:
        f = SweepFile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{source}: {_format_errors(exc)}") from None
    except ValueError as exc:  # from the dotted-key flattening
        raise ConfigError(f"{source}: {exc}") from None
    params = {
        k: p.model_dump(exclude_none=True, exclude_defaults=True) for k, p in f.parameters.items()
    }
    if f.design in RANGED:
        for k, p in f.parameters.items():
            params[k]["scale"] = p.scale
    spec = SweepSpec(name, f.base, f.design, params, dict(f.fixed), [dict(p) for p in f.points],
                     f.samples, f.seed, f.max_worker_deaths, f.description)  # fmt: skip
    try:
        spec.resolve()  # validates every point's keys and ranges before any work
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    return spec


def run_point(base: str, overrides: dict[str, Any], keep: str | None = None) -> dict[str, Any]:
    """Run one point; never raises for a model failure (the error is the row's message)."""
    from ..simulate import simulate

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


#: The fields every journal line has, and their types.
_ROW: dict[str, type | tuple[type, ...]] = {"key": str, "index": int, "point": dict, "status": str, "error": str, "metrics": dict,
        "wall_time_s": (int, float)}  # fmt: skip


class Journal:
    """Append-only record of finished runs; the results table is derived from it.

    A line that is not JSON (a torn write) or lacks a field is skipped with a warning: its run is
    simply redone. Appending after a torn last line starts on a new line.
    """

    def __init__(self, out: Path):
        self.path = out / "journal.jsonl"
        self.out = out
        self.rows: dict[str, dict[str, Any]] = {}
        self._torn = False
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        self._torn = bool(data) and not data.endswith(b"\n")
        for n, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
            if not line.strip():
                continue
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                log.warning("%s line %d: not valid JSON (a torn write?), skipped; that run is redone",
                            self.path, n)  # fmt: skip
                continue
            bad = [
                k for k, t in _ROW.items() if not isinstance(r, dict) or not isinstance(r.get(k), t)
            ]
            if bad:
                log.warning("%s line %d: no valid %s, skipped; that run is redone",
                            self.path, n, ", ".join(bad))  # fmt: skip
                continue
            self.rows[r["key"]] = r

    def add(self, row: dict[str, Any]) -> None:
        self.rows[row["key"]] = row
        with self.path.open("a") as f:
            if self._torn:
                f.write("\n")
                self._torn = False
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
            vals = [r["point"].get(p, np.nan) for r in rows]
            numeric = all(isinstance(v, (int, float)) for v in vals)
            data[p] = ("run", np.array(vals, dtype=float if numeric else object))
            if not numeric:
                data[p] = ("run", np.array([str(v) for v in vals], dtype=object))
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
    if out.exists() and not out.is_dir():
        raise ConfigError(f"output directory {str(out)!r}: exists and is not a directory")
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
    """Run every point not yet in the journal; returns counts {total, done, ok, failed, computed}.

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
    _check_directory(out, record_, overwrite)
    client = _connect(scheduler) if isinstance(scheduler, str) else scheduler
    try:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"output directory {str(out)!r}: {exc.strerror or exc}") from None
        if overwrite:
            _clear(out)
        tmp = out / f".spec.{os.getpid()}.tmp"
        tmp.write_text(json.dumps(record_, indent=1, default=str))
        os.replace(tmp, out / "spec.json")
        return _run(spec, out, points, keys, jobs, client, keep_runs, progress, runner)
    finally:
        if client is not None and client is not scheduler:
            client.close()


def _run(spec, out, points, keys, jobs, client, keep_runs, progress, runner) -> dict[str, int]:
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

    interrupted: KeyboardInterrupt | None = None
    try:
        if client is not None:
            _run_dask(client, todo, args_of, record, runner)
        else:
            _run_local(max(1, jobs or os.cpu_count() or 1), todo, args_of, record, runner,
                       spec.max_worker_deaths)  # fmt: skip
    except KeyboardInterrupt as exc:
        interrupted = exc
    finally:
        if bar:
            bar.close()
        journal.write_table(keys)
    rows = [journal.rows[k] for k in keys if k in journal.rows]
    if interrupted is not None:
        raise _workers.as_interrupted(interrupted, len(rows), len(points)) from None
    return {"total": len(points), "done": len(rows), "ok": sum(r["status"] == "ok" for r in rows),
            "failed": sum(r["status"] != "ok" for r in rows), "computed": len(todo)}  # fmt: skip


GRACE_S = 0.5  # on an interrupt, how long finished runs in transit from the workers are awaited


def _run_local(jobs, todo, args_of, record, runner, max_deaths) -> None:
    """Local processes. When a worker dies, the pool is rebuilt; the runs that were in flight are
    retried one at a time, and a run that kills its worker ``max_deaths`` times is marked failed."""
    deaths: dict[str, int] = {}
    queue = list(todo)
    while queue:
        suspects = []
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

            def harvest(done: set, futs: dict = futs, suspects: list = suspects) -> None:
                for f in done:
                    item = futs[f]
                    try:
                        record(*item, f.result())
                    except BrokenProcessPool:
                        suspects.append(item)
                    except Exception as exc:
                        record(*item, {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                                       "metrics": {}, "wall_time_s": 0.0})  # fmt: skip

            try:
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    harvest(done)
            except KeyboardInterrupt:
                # keep the runs that finished: also those whose results are still in transit
                # from the workers (a short grace), then stop the pool
                done, _ = wait(pending, timeout=GRACE_S)
                harvest({f for f in done if not f.cancelled() and f.exception() is None})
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
                            record(*item, {"status": "failed", "metrics": {}, "wall_time_s": 0.0,
                                           "error": f"worker process died {deaths[k]} times running this point"})  # fmt: skip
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
                record(*item, {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                               "metrics": {}, "wall_time_s": 0.0})  # fmt: skip
    except BaseException:
        client.cancel(list(futs))
        raise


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


def _tick(v: Any) -> str:
    return f"{v:g}" if isinstance(v, (int, float, np.number)) else str(v)


DEFAULT_METRICS = ("wave_speed_ratio", "swim_speed", "slip", "work_net")


def sweep_report(out: Path, metrics: Sequence[str] | None = None) -> Path:
    """Response plots (lines, heat maps or scatter) and, for Sobol' designs, the indices with
    confidence intervals; PNGs and ``DIR/report.md``.

    ``metrics`` default to those of :data:`DEFAULT_METRICS` the table has; a metric named
    explicitly that the table lacks raises ConfigError before anything is written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import xarray as xr

    try:
        spec_d = json.loads((out / "spec.json").read_text())
        spec = SweepSpec(**{k: v for k, v in spec_d.items() if k in SweepSpec.__dataclass_fields__})
        ds = xr.load_dataset(out / "results.nc", engine="h5netcdf")
    except (OSError, ValueError, TypeError) as exc:
        raise ConfigError(f"{out}: not a readable sweep directory ({exc})") from None
    available = sorted(
        str(v).removeprefix("metric.") for v in ds.data_vars if str(v).startswith("metric.")
    )
    if metrics is None:
        metrics = [m for m in DEFAULT_METRICS if m in available]
    else:
        unknown = [m for m in metrics if m not in available]
        if unknown or not metrics:
            raise ConfigError(
                f"--metrics {','.join(metrics)}: {', '.join(map(repr, unknown)) or 'none given'} "
                f"not in {out / 'results.nc'} (available: {', '.join(available) or 'none: no run succeeded'})"
            )
    ok = ds.status.values == "ok"
    params = (
        list(spec.parameters)
        if spec.parameters
        else sorted({k for p in spec.points_list for k in p})
    )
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
            ax1.set_xticks(range(len(va)), [_tick(v) for v in va])
            ax1.set_yticks(range(len(vb)), [_tick(v) for v in vb])
            ax1.set_xlabel(a)
            ax1.set_ylabel(b)
            fig.colorbar(im, ax=ax1, label=m)
            for j, xb in enumerate(vb):
                ax2.plot(va, grid[j], "-o", ms=3, label=f"{b} = {_tick(xb)}")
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
