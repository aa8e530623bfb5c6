"""The reproduction report: metrics recomputed from the run files, every table and figure, written
once as markdown and rendered to HTML (:class:`.report.Report`), plus ``metrics.json``.

The sections held to the source (summary, claims, analysis uncertainty, mechanism checks) come from
:mod:`.paper`; the CPG extension and the water-inertia study from :mod:`.reproduce_extension`.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._version import __version__, config_hash, provenance
from . import paper
from .paper_mechanisms import mechanism_section
from .report import Report, save_figure
from .reproduce_extension import extension_section, water_section
from .reproduce_figures import figures_section
from .resolution import fine_metrics
from .runs import INTERPRETATION_BASES, RunSpec
from .what_it_takes_report import takes_section

__all__ = ["LAMPREY", "PUBLISHED", "TABLE_KEYS", "write_report"]

#: Published control values (experiments.md).
PUBLISHED = {
    "wave_speed_ratio": 0.78,
    "curvature_wave_speed": 0.78,
    "swim_speed": 0.40,
    "slip": 0.51,
}
LAMPREY = {"phase_lag_24": 0.10, "phase_lag_76": 0.23}
#: Columns of the metric tables: (metric, heading, format); work is shown in mJ.
TABLE_KEYS = [
    ("wave_speed_ratio", "ratio", "{:.3f}"),
    ("curvature_wave_speed", "c_κ (BL/s)", "{:.3f}"),
    ("curvature_wave_speed_harmonic", "c_κ harmonic", "{:.3f}"),
    ("swim_speed", "U (BL/s)", "{:.3f}"),
    ("slip", "slip", "{:.3f}"),
    ("head_amplitude", "head amp (BL)", "{:.3f}"),
    ("tail_amplitude", "tail amp (BL)", "{:.3f}"),
    ("work_net", "W net (mJ)", "{:.4f}"),
    ("work_positive", "W+ (mJ)", "{:.4f}"),
    ("work_negative", "W− (mJ)", "{:.4f}"),
    ("phase_lag_24", "lag 24 %", "{:.3f}"),
    ("phase_lag_76", "lag 76 %", "{:.3f}"),
]
#: Placeholder for the wall time, filled in just before the report is written.
_WALL = "@@WALL_TIME@@"


def _fmt(m: dict[str, Any], key: str, fmt: str) -> str:
    v = m.get(key)
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "–"
    if key.startswith("work"):
        v = v * 1e3
    return fmt.format(v)


def _metric_rows(
    names: list[str], metrics: dict[str, dict[str, Any]], labels: dict[str, str]
) -> list[list[str]]:
    return [
        [labels.get(n, n) + ("" if metrics[n].get("steady", True) else " (not steady)")]
        + [_fmt(metrics[n], k, f) for k, _, f in TABLE_KEYS]
        for n in names
        if n in metrics
    ]


def write_report(
    specs: Sequence[RunSpec],
    out: Path,
    status: dict[str, str],
    quick: bool,
    started: float,
    reading: str | None = None,
    resolution: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Metrics from the run files, figures, report.md / report.html / metrics.json.

    ``resolution``: the N = 84 runs' state (:func:`anguilliform.experiments.reproduce.reproduce`:
    ``computed``, ``reason``, ``calibration``); their runs are the specs of group "resolution".

    ``started`` is the ``time.perf_counter()`` of the command's start: the wall time in the report
    covers everything up to writing it (runs, the report's own perturbation runs, figures).
    """
    import time

    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    results, metrics = _load_runs(specs, out, status)
    control = next((s.config() for s in specs if s.name == "control"), None)
    head = {
        "mode": "quick" if quick else "full",
        **provenance(control),
        "config_hashes": {n: config_hash(r.config.to_toml()) for n, r in results.items()},
    }
    write_text_atomic(
        out / "metrics.json", json.dumps({**head, **metrics}, indent=1, default=float)
    )
    exp_names = [s.name for s in specs if s.group == "experiment"]
    fine = fine_metrics(
        {s.name: metrics[s.name] for s in specs if s.group == "resolution" and s.name in metrics}
    )
    resolution = dict(resolution or {"computed": False, "reason": "not computed"})
    records = paper.write_paper_json(
        out, {n: metrics[n] for n in exp_names if n in metrics}, quick, control, fine, resolution
    )
    gain = results["control"].config.muscle.curvature_gain if "control" in results else None
    labels = {s.name: s.label for s in specs}
    doc = Report()
    _preamble(doc, specs, status, quick, reading, records, metrics, gain, head)
    paper.claims_section(doc, records, resolution)
    paper.uncertainty_section(doc, specs, metrics, exp_names, gain)
    if reading is None:
        takes_section(doc, out)
    mechanism_section(
        doc,
        specs,
        metrics,
        figs,
        lambda fig, name, cap, alt: save_figure(doc, figs, fig, name, cap, alt),
        reading,
    )
    _experiments_section(doc, exp_names, metrics, labels)
    _convergence_section(doc, specs, results, metrics, labels)
    _interpretations_section(doc, specs, metrics, labels)
    extension_section(doc, specs, results, metrics, figs)
    figures_section(doc, exp_names, results, figs)
    water_section(doc, specs, results, metrics, figs)
    doc.h(2, "Configuration of the control run")
    if "control" in results:
        doc.code(results["control"].config.to_toml(), "toml")
    wall = f"{time.perf_counter() - started:.0f}"
    doc.blocks = [x.replace(_WALL, wall) for x in doc.blocks]
    doc.write(out, "anguilliform reproduction report")
    return metrics


def _load_runs(
    specs: Sequence[RunSpec], out: Path, status: dict[str, str]
) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """The results and metrics of every run computed or reused (failed runs left out)."""
    from ..driver import open_result

    results = {}
    metrics: dict[str, dict[str, Any]] = {}
    for s in specs:
        p = out / "runs" / f"{s.name}.nc"
        if p.exists() and status.get(s.name, "").split(":")[0] in ("computed", "reused"):
            results[s.name] = open_result(p)
            metrics[s.name] = results[s.name].metrics()
    return results, metrics


def _preamble(
    doc: Report,
    specs: Sequence[RunSpec],
    status: dict[str, str],
    quick: bool,
    reading: str | None,
    records: list[dict[str, Any]],
    metrics: dict[str, dict[str, Any]],
    gain: float | None,
    head: dict[str, Any],
) -> None:
    """Title, mode and provenance (version, hashes, date, machine, run counts, wall time), the
    summary, the contents list and the failed runs."""
    shift = paper.calibration_shift(specs, metrics, gain=gain)
    doc.h(1, "anguilliform reproduction report" + (" — QUICK SMOKE MODE" if quick else ""))
    doc.p(
        f"mode: **{head['mode']}**; anguilliform {head['anguilliform_version']}; config hash "
        f"`{head['config_hash']}` (the control run); lock hash `{head['lock_hash']}`"
    )
    if quick:
        doc.p(
            "QUICK MODE: short runs (3 s, N = 21, no steady-state criterion). These numbers are a smoke test of the pipeline, not results; run `anguilliform reproduce` without --quick for the reproduction."
        )
    doc.p(
        f"anguilliform {__version__}; {_dt.datetime.now().isoformat(timespec='seconds')}; {platform.node()} ({platform.platform()}, {os.cpu_count()} cores, Python {platform.python_version()}); {len(specs)} runs, {sum(v == 'computed' for v in status.values())} computed, {sum(v == 'reused' for v in status.values())} reused, wall time {_WALL} s."
    )
    if reading is not None:
        from .readings import FITTED_LABEL

        doc.p(
            f"> **Reading `{reading}` applied to every run: {FITTED_LABEL}**, not the spec's "
            "defaults (docs/reproduction.md)."
        )
    paper.summary(doc, records, metrics, shift, quick, reading, gain)
    doc.toc()
    failed = {k: v for k, v in status.items() if v.startswith("failed")}
    if failed:
        doc.h(2, "Failed runs")
        doc.table(["run", "error"], [[k, v] for k, v in failed.items()])


def _experiments_section(
    doc: Report, exp: list[str], metrics: dict[str, dict[str, Any]], labels: dict[str, str]
) -> None:
    """Every experiment's metrics, with the published control values and the differences."""
    header = ["experiment"] + [h for _, h, _ in TABLE_KEYS]
    doc.h(2, "Experiments")
    rows = _metric_rows(exp, metrics, labels)
    if "control" in metrics:
        c = metrics["control"]
        pub = ["published control"] + [
            (
                f"{PUBLISHED[k]:.2f}"
                if k in PUBLISHED
                else f"{LAMPREY[k]:.2f} (lamprey)"
                if k in LAMPREY
                else "–"
            )
            for k, _, _ in TABLE_KEYS
        ]
        diff = ["control − published"] + [
            (f"{c[k] - PUBLISHED[k]:+.3f}" if k in PUBLISHED and c.get(k) is not None else "–")
            for k, _, _ in TABLE_KEYS
        ]
        rows = [*rows[:1], pub, diff, *rows[1:]]
    doc.table(header, rows)
    doc.p(
        "c_ζ is calibrated once so that the control ratio is 0.78 (`anguilliform calibrate`); every other number is a prediction. Work is the sum over all muscles over the last full cycle; lags are fractions of a cycle from activation onset to maximal convex curvature. 'c_κ harmonic' (beyond the source) times each joint's curvature by the maximum of its first Fourier harmonic instead of its sample maximum; where the curvature waveform is far from sinusoidal (no_lv, no_velocity, no_taper) the source's peak-based speed exceeds it by up to 20 %."
    )
    if "turn" in metrics and metrics["turn"].get("turning_radius"):
        doc.p(
            f"turn: turning radius {metrics['turn']['turning_radius']:.2f} BL, heading change {np.degrees(metrics['turn']['heading_drift']):.1f}° per cycle (towards the stronger, left side)."
        )


def _convergence_section(
    doc: Report,
    specs: Sequence[RunSpec],
    results: dict[str, Any],
    metrics: dict[str, dict[str, Any]],
    labels: dict[str, str],
) -> None:
    """The control at finer links and tolerances, and the relative changes."""
    conv = ["control"] + [s.name for s in specs if s.group == "convergence"]
    if len(conv) <= 1 or "control" not in metrics:
        return
    doc.h(2, "Convergence (control)")
    sim = results["control"].config.simulation
    labels2 = {**labels, "control": f"N = {sim.n_links}, rtol {sim.rtol:g}"}
    doc.table(["run"] + [h for _, h, _ in TABLE_KEYS], _metric_rows(conv, metrics, labels2))
    ref = metrics["control"]
    rel = []
    for n in conv[1:]:
        if n in metrics:
            rel.append(
                [labels[n]]
                + [
                    (
                        f"{(metrics[n][k] - ref[k]) / abs(ref[k]):+.1e}"
                        if metrics[n].get(k) and ref.get(k)
                        else "–"
                    )
                    for k, _, _ in TABLE_KEYS
                ]
            )
    doc.p("Relative change against the N = 21 control:")
    doc.table(["run"] + [h for _, h, _ in TABLE_KEYS], rel)


def _interpretations_section(
    doc: Report,
    specs: Sequence[RunSpec],
    metrics: dict[str, dict[str, Any]],
    labels: dict[str, str],
) -> None:
    """Each named alternative of spec §10 alone, under each of its base presets."""
    interp = [s.name for s in specs if s.group == "interpretation"]
    if not interp:
        return
    doc.h(2, "Interpretations (spec §10), one at a time")
    for b in INTERPRETATION_BASES:
        names = [b] + [n for n in interp if n.startswith(f"interp_{b}_")]
        labels3 = {**labels, b: f"{b}: defaults"}
        doc.h(3, b)
        doc.table(
            ["reading"] + [h for _, h, _ in TABLE_KEYS], _metric_rows(names, metrics, labels3)
        )
