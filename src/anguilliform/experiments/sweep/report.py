"""The report of a sweep directory: response figures of each metric, and for Sobol' designs the
first-order and total indices with their confidence intervals (``DIR/report.md``)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..._io import write_text_atomic
from ...config import ConfigError
from .spec import SweepSpec

__all__ = ["DEFAULT_METRICS", "sobol_indices", "sweep_report"]


def sobol_indices(
    problem: dict[str, Any], y: np.ndarray, seed: int = 12345
) -> dict[str, np.ndarray]:
    """First-order and total Sobol' indices with 95 % confidence intervals (SALib)."""
    from SALib.analyze import sobol

    res = sobol.analyze(problem, np.asarray(y, float), calc_second_order=False, seed=seed)
    return {k: np.asarray(res[k]) for k in ("S1", "S1_conf", "ST", "ST_conf")}


DEFAULT_METRICS = ("wave_speed_ratio", "swim_speed", "slip", "work_net")


def sweep_report(out: Path, metrics: Sequence[str] | None = None) -> Path:
    """Response plots (lines, heat maps or scatter) and, for Sobol' designs, the indices with
    confidence intervals; PNGs and ``DIR/report.md``.

    ``metrics`` default to those of :data:`DEFAULT_METRICS` the table has; a metric named
    explicitly that the table lacks raises ConfigError before anything is written.
    """
    from ...viz._save import save_png
    from ...viz.sweep import plot_response

    spec, ds = _load(out)
    metrics = _chosen_metrics(out, ds, metrics)
    ok = ds.status.values == "ok"
    params = (
        list(spec.parameters)
        if spec.parameters
        else sorted({k for p in spec.points_list for k in p})
    )
    log_params = [k for k, p in spec.parameters.items() if p.get("scale") == "log"]
    lines = _summary(spec, ds, ok)
    figs = []
    for m in metrics:
        fig = plot_response(ds, params, m, design=spec.design, log_params=log_params,
                            title=f"{spec.name}: {m}")  # fmt: skip
        save_png(fig, out / f"response_{m}.png", dpi=100)
        figs.append(f"response_{m}.png")
    if spec.design == "sobol":
        lines += _sobol_section(out, spec, ds, ok, metrics, figs)
    lines += [f"![{f}]({f})\n" for f in figs]
    return write_text_atomic(out / "report.md", "\n".join(lines))


def _load(out: Path) -> tuple[SweepSpec, Any]:
    """The specification (``spec.json``) and the results table of a sweep directory."""
    import xarray as xr

    try:
        spec_d = json.loads((out / "spec.json").read_text())
        spec = SweepSpec(**{k: v for k, v in spec_d.items() if k in SweepSpec.__dataclass_fields__})
        ds = xr.load_dataset(out / "results.nc", engine="h5netcdf")
    except (OSError, ValueError, TypeError) as exc:
        raise ConfigError(f"{out}: not a readable sweep directory ({exc})") from None
    return spec, ds


def _chosen_metrics(out: Path, ds: Any, metrics: Sequence[str] | None) -> list[str]:
    available = sorted(
        str(v).removeprefix("metric.") for v in ds.data_vars if str(v).startswith("metric.")
    )
    if metrics is None:
        return [m for m in DEFAULT_METRICS if m in available]
    unknown = [m for m in metrics if m not in available]
    if unknown or not metrics:
        raise ConfigError(
            f"--metrics {','.join(metrics)}: {', '.join(map(repr, unknown)) or 'none given'} "
            f"not in {out / 'results.nc'} (available: {', '.join(available) or 'none: no run succeeded'})"
        )
    return list(metrics)


def _summary(spec: SweepSpec, ds: Any, ok: np.ndarray) -> list[str]:
    """The report's heading, run counts and the table of failed runs."""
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
    return lines


def _sobol_section(
    out: Path, spec: SweepSpec, ds: Any, ok: np.ndarray, metrics: Sequence[str], figs: list[str]
) -> list[str]:
    """The indices table (and figure, appended to ``figs``); none when a run failed, since the
    Saltelli estimators need every point of the design."""
    from ...viz._save import save_png
    from ...viz.sweep import plot_sobol

    prob = spec.problem()
    lines = ["## Sobol' indices (95 % confidence)\n"]
    if (~ok).any():
        lines.append(
            f"{int((~ok).sum())} runs failed: the Saltelli design is incomplete, indices not computed.\n"
        )
        return lines
    lines.append("| metric | parameter | S1 | ST |\n|---|---|---|---|")
    indices = {m: sobol_indices(prob, ds[f"metric.{m}"].values, spec.seed) for m in metrics}
    for m, idx in indices.items():
        for n, s1, c1, st, ct in zip(
            prob["names"], idx["S1"], idx["S1_conf"], idx["ST"], idx["ST_conf"], strict=True
        ):
            lines.append(f"| {m} | {n} | {s1:.3f} ± {c1:.3f} | {st:.3f} ± {ct:.3f} |")
    save_png(plot_sobol(prob["names"], indices), out / "sobol_indices.png", dpi=100)
    figs.append("sobol_indices.png")
    lines.append("")
    return lines
