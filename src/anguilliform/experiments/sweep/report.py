"""The report of a sweep directory: response figures of each metric, and for Sobol' designs the
first-order and total indices with their confidence intervals (``DIR/report.md``).

Points that did not swim steadily (``metric.steady`` = 0: transient metrics, docs/metrics.md) are
counted and listed, drawn hollow, and left out of the Sobol' indices unless ``include_transients``;
so are points whose metric is null (NaN in the table)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..._io import write_text_atomic
from ...analysis.metrics import METRIC_UNITS
from ...config import ConfigError
from ...config.symbols import parameter_rows
from .spec import SweepSpec
from .table import read_sweep

__all__ = ["DEFAULT_METRICS", "sobol_indices", "steady_mask", "sweep_report", "unsteady_count"]


def sobol_indices(
    problem: dict[str, Any], y: np.ndarray, seed: int = 12345
) -> dict[str, np.ndarray]:
    """First-order and total Sobol' indices with 95 % confidence intervals (SALib)."""
    from SALib.analyze import sobol

    res = sobol.analyze(problem, np.asarray(y, float), calc_second_order=False, seed=seed)
    return {k: np.asarray(res[k]) for k in ("S1", "S1_conf", "ST", "ST_conf")}


DEFAULT_METRICS = ("wave_speed_ratio", "swim_speed", "slip", "work_net")


def steady_mask(ds: Any) -> np.ndarray:
    """True for every run of the table that swam steadily (``metric.steady`` = 1); every run when
    the table does not record steadiness (a sweep made before it was a metric)."""
    if "metric.steady" not in ds:
        return np.ones(ds.sizes["run"], dtype=bool)
    return np.asarray(ds["metric.steady"].values == 1)


def unsteady_count(out: Path) -> tuple[int, int]:
    """(unsteady, ok) runs of the sweep directory ``out``'s table."""
    _, ds = _load(out)
    ok = ds.status.values == "ok"
    return int((ok & ~steady_mask(ds)).sum()), int(ok.sum())


def sweep_report(
    out: Path, metrics: Sequence[str] | None = None, *, include_transients: bool = False
) -> Path:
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
    steady = steady_mask(ds)
    params = (
        list(spec.parameters)
        if spec.parameters
        else sorted({k for p in spec.points_list for k in p})
    )
    log_params = [k for k in params if _log_spaced(spec, k)]
    labels = {k: axis_label(k) for k in [*params, *(f"metric.{m}" for m in metrics)]}
    lines = _summary(spec, ds, ok) + _unsteady_section(ds, ok, steady, include_transients)
    figs = []
    for m in metrics:
        fig = plot_response(
            ds,
            params,
            m,
            design=spec.design,
            log_params=log_params,
            title=f"{spec.name}: {m}",
            steady=steady,
            labels=labels,
        )
        save_png(fig, out / f"response_{m}.png", dpi=100)
        figs.append(f"response_{m}.png")
    if spec.design == "sobol":
        use = ok if include_transients else ok & steady
        lines += _sobol_section(out, spec, ds, ok, use, metrics, figs)
    lines += [f"![{f}]({f})\n" for f in figs]
    lines += _points_section(ds, params, metrics, ok, steady)
    return write_text_atomic(out / "report.md", "\n".join(lines))


def axis_label(key: str) -> str:
    """An axis label with its unit: ``body.young_modulus`` -> ``body.young_modulus E (Pa)``,
    ``metric.swim_speed`` -> ``swim_speed (BL/s)``; ``dimensionless`` for a ratio or count."""
    if key.startswith("metric."):
        name = key.removeprefix("metric.")
        unit = METRIC_UNITS.get(name, "")
        return f"{name} ({'0 or 1' if unit == 'boolean' else _shown_unit(unit)})"
    row = next((r for r in parameter_rows() if r.key == key), None)
    if row is None:
        return key
    symbol = f" {row.symbol}" if row.symbol and len(row.symbol) < 6 else ""
    return f"{key}{symbol} ({_shown_unit(row.unit)})"


def _shown_unit(unit: str) -> str:
    return "dimensionless" if unit in ("", "1", "dimensionless") else unit


def _log_spaced(spec: SweepSpec, key: str) -> bool:
    """A parameter drawn on a log axis: ``scale = "log"``, or grid values (at least three, all
    positive) in a geometric progression that is not also an arithmetic one."""
    p = spec.parameters.get(key, {})
    if p.get("scale") == "log":
        return True
    vals = p.get("values") or []
    if len(vals) < 3 or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals
    ):
        return False
    v = np.sort(np.asarray(vals, dtype=float))
    if v[0] <= 0:
        return False
    ratios, steps = v[1:] / v[:-1], np.diff(v)
    return bool(np.allclose(ratios, ratios[0], rtol=1e-6) and not np.allclose(steps, steps[0]))


def _mark(ok: bool, steady: bool) -> str:
    return "✗ failed" if not ok else ("✓ steady" if steady else "○ not steady")


def _points_section(
    ds: Any, params: Sequence[str], metrics: Sequence[str], ok: np.ndarray, steady: np.ndarray
) -> list[str]:
    """The table of every point: its index, the varied values, the chosen metrics (units in
    the header) and a mark (✓ steady, ○ not steady: transient metrics, ✗ failed)."""
    head = [
        "point",
        *(axis_label(p) for p in params),
        *(axis_label(f"metric.{m}") for m in metrics),
    ]
    lines = [
        "## Every point\n",
        "✓ steady, ○ not steady (transient metrics), ✗ failed (its error in the table above).\n",
        "| " + " | ".join([*head, "outcome"]) + " |",
        "|" + "---|" * (len(head) + 1),
    ]
    order = np.argsort(ds["index"].values, kind="stable")
    for i in order:
        cells = [str(int(ds["index"].values[i]))]
        cells += [_cell(ds[p].values[i]) if p in ds else "–" for p in params]
        cells += [_cell(ds[f"metric.{m}"].values[i]) for m in metrics]
        lines.append("| " + " | ".join([*cells, _mark(bool(ok[i]), bool(steady[i]))]) + " |")
    return [*lines, ""]


def _cell(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return "–" if not np.isfinite(v) else f"{v:.4g}"
    return str(v)


def _load(out: Path) -> tuple[SweepSpec, Any]:
    """The specification (``spec.json``) and the results table of a sweep directory."""
    return read_sweep(out)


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
    lines = [
        f"# Sweep `{spec.name}`\n",
        *([f"{spec.description}\n"] if spec.description else []),
        f"base `{spec.base}`, design `{spec.design}`, seed {spec.seed}, "
        f"{ds.sizes['run']} runs: {int(ok.sum())} ok, {int((~ok).sum())} failed; total run time "
        f"{float(ds.wall_time_s.sum()):.0f} s.\n",
    ]
    if (~ok).any():
        lines.append("| failed run | error |\n|---|---|")
        lines += [
            f"| {int(i)} | {str(e)[:120]} |"
            for i, e in zip(ds["index"].values[~ok], ds.error.values[~ok], strict=True)
        ]
        lines.append("")
    return lines


def _unsteady_section(
    ds: Any, ok: np.ndarray, steady: np.ndarray, include_transients: bool
) -> list[str]:
    """How many successful runs did not swim steadily, and which (at most 50 listed)."""
    bad = ok & ~steady
    if "metric.steady" not in ds:
        return [
            "Steadiness not recorded in this table (a sweep made before `steady` was a metric).\n"
        ]
    where = "included in" if include_transients else "excluded from"
    lines = [
        f"**{int(bad.sum())} of {int(ok.sum())} successful runs are not steady** (the cycle-mean "
        "speed still changed by more than `simulation.steady_tolerance` between the last two "
        "cycles, or fewer than three cycles): their metrics are transients; hollow markers in "
        f"the figures; {where} the Sobol' indices"
        f"{'' if include_transients else ' (sweep-report --include-transients keeps them)'}.\n"
    ]
    if bad.any():
        drift = (
            ds["metric.speed_drift_per_cycle"].values
            if "metric.speed_drift_per_cycle" in ds
            else np.full(ds.sizes["run"], np.nan)
        )
        lines.append("| unsteady run | speed drift per cycle |\n|---|---|")
        lines += [
            f"| {int(i)} | {d:.3g} |"
            for i, d in list(zip(ds["index"].values[bad], drift[bad], strict=True))[:50]
        ]
        lines.append("")
    return lines


def _saltelli_blocks(use: np.ndarray, n_params: int) -> np.ndarray:
    """The runs of the Saltelli blocks (A, AB_1 … AB_D, B of one base sample) whose every run is
    usable: the estimators average over base samples, so whole blocks can be left out."""
    size = n_params + 2
    blocks = use.reshape(-1, size).all(axis=1)
    return np.repeat(blocks, size)


def _sobol_section(
    out: Path,
    spec: SweepSpec,
    ds: Any,
    ok: np.ndarray,
    use: np.ndarray,
    metrics: Sequence[str],
    figs: list[str],
) -> list[str]:
    """The indices table (and figure, appended to ``figs``); none when a run failed, since the
    Saltelli estimators need every point of the design. Runs not in ``use`` (unsteady) or with a
    null metric leave out their whole Saltelli block (:func:`_saltelli_blocks`)."""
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
    n_blocks = ok.size // (len(prob["names"]) + 2)
    indices, skipped = {}, []
    for m in metrics:
        y = ds[f"metric.{m}"].values
        keep = _saltelli_blocks(use & np.isfinite(y), len(prob["names"]))
        kept = int(keep.sum()) // (len(prob["names"]) + 2)
        if kept < n_blocks:
            skipped.append(
                f"{m}: {n_blocks - kept} of {n_blocks} base samples left out "
                f"({int((~keep).sum())} runs; unsteady or null)"
            )
        if kept < 2:
            continue
        indices[m] = sobol_indices(prob, y[keep], spec.seed)
    for m, idx in indices.items():
        for n, s1, c1, st, ct in zip(
            prob["names"], idx["S1"], idx["S1_conf"], idx["ST"], idx["ST_conf"], strict=True
        ):
            lines.append(f"| {m} | {n} | {s1:.3f} ± {c1:.3f} | {st:.3f} ± {ct:.3f} |")
    lines.append("")
    lines += [f"Excluded from the indices: {t}." for t in skipped]
    if not indices:
        lines.append("No metric has two complete Saltelli blocks: indices not computed.\n")
        return lines
    save_png(plot_sobol(prob["names"], indices), out / "sobol_indices.png", dpi=100)
    figs.append("sobol_indices.png")
    lines.append("")
    return lines
