"""The sweep specification: the TOML file validated by pydantic (:class:`SweepFile`), the resolved
:class:`SweepSpec` (its design's points and their identities) and :func:`load_sweep`.

Every key, its type, default and allowed values: docs/sweeps.md. A point's identity is a hash of
its fully resolved configuration and the package version (:func:`point_key`).
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..._version import __version__, config_hash, provenance
from ...config import ConfigError, load_config

__all__ = [
    "DESIGNS",
    "RANGED",
    "SweepDirectoryError",
    "SweepFile",
    "SweepParameter",
    "SweepSpec",
    "load_sweep",
    "point_key",
    "sweep_spec",
]

DESIGNS = ("grid", "points", "random", "lhs", "sobol")
RANGED = ("random", "lhs", "sobol")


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
            out.append(
                {
                    k: (float(10**v) if p.get("scale") == "log" else float(v))
                    for (k, p), v in zip(self.parameters.items(), row, strict=True)
                }
            )
        return out

    def resolve(self) -> tuple[list[dict[str, Any]], list[str]]:
        """The points and their keys; raises ConfigError for an invalid point or two equal ones."""
        points, keys, _ = self._resolved
        return points, keys

    def config_hashes(self) -> list[str]:
        """Every point's configuration hash (``_version.config_hash``; its key is the first 20
        digits), in design order."""
        return self._resolved[2]

    @cached_property
    def _resolved(self) -> tuple[list[dict[str, Any]], list[str], list[str]]:
        points = self.points()
        keys: list[str] = []
        hashes: list[str] = []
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
            full = config_hash(cfg.to_toml() + (json.dumps(meta, sort_keys=True) if meta else ""))
            k = full[:20]  # point_key
            if k in seen:
                raise ConfigError(
                    f"points {seen[k]} {points[seen[k]]} and {i} {pt} are the "
                    "same configuration; every point must differ"
                )
            seen[k] = i
            keys.append(k)
            hashes.append(full)
        return points, keys, hashes

    def record(self, keys: Sequence[str]) -> dict[str, Any]:
        """What ``spec.json`` holds: the specification and the identity of its points."""
        return {
            **{f.name: getattr(self, f.name) for f in fields(self)},
            **provenance(self._base_toml()),
            "points_sha256": _digest(keys),
            "n_points": len(keys),
        }

    def _base_toml(self) -> str | None:
        """The resolved configuration every point starts from (the base with ``[fixed]``)."""
        try:
            return load_config(self.base, self.fixed).to_toml()
        except ConfigError:  # fixed keys valid only with a point's own (e.g. a cross check)
            return None


def point_key(config_toml: str, version: str = __version__) -> str:
    """A point's identity: the first 20 digits of its configuration hash (``_version.config_hash``:
    its resolved configuration, as TOML, and the package version)."""
    return config_hash(config_toml, version)[:20]


def _digest(keys: Sequence[str]) -> str:
    return hashlib.sha256("\n".join(keys).encode()).hexdigest()


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep specification (a TOML file, or the name of a shipped one); every
    point's configuration is validated too.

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
    return sweep_spec(data, name, where=str(source))


def sweep_spec(data: dict[str, Any], name: str = "sweep", *, where: str = "") -> SweepSpec:
    """A specification from its TOML tables as a mapping (the keys of docs/sweeps.md), validated
    as :func:`load_sweep` validates a file; ``where`` (the file) prefixes the error messages."""
    where = where or f"sweep {name!r}"
    try:
        f = SweepFile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{where}: {_format_errors(exc)}") from None
    except ValueError as exc:  # from the dotted-key flattening
        raise ConfigError(f"{where}: {exc}") from None
    params = {
        k: p.model_dump(exclude_none=True, exclude_defaults=True) for k, p in f.parameters.items()
    }
    if f.design in RANGED:
        for k, p in f.parameters.items():
            params[k]["scale"] = p.scale
    spec = SweepSpec(
        name, f.base, f.design, params, dict(f.fixed), [dict(p) for p in f.points],
        f.samples, f.seed, f.max_worker_deaths, f.description,
    )  # fmt: skip
    try:
        spec.resolve()  # validates every point's keys and ranges before any work
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return spec
