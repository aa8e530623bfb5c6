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
from .report import Report, save_figure
from .reproduce_extension import extension_section, water_section
from .runs import INTERPRETATION_BASES, RunSpec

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
) -> dict[str, Any]:
    """Metrics from the run files, figures, report.md / report.html / metrics.json.

    ``started`` is the ``time.perf_counter()`` of the command's start: the wall time in the report
    covers everything up to writing it (runs, the report's own perturbation runs, figures).
    """
    import time

    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    results, metrics = _load_runs(specs, out, status)
    control = next((s.config() for s in specs if s.name == "control"), None)
    head = {"mode": "quick" if quick else "full", **provenance(control),
            "config_hashes": {n: config_hash(r.config.to_toml()) for n, r in results.items()}}  # fmt: skip
    write_text_atomic(
        out / "metrics.json", json.dumps({**head, **metrics}, indent=1, default=float)
    )
    exp_names = [s.name for s in specs if s.group == "experiment"]
    records = paper.write_paper_json(out, {n: metrics[n] for n in exp_names if n in metrics},
                                     quick, control)  # fmt: skip
    gain = results["control"].config.muscle.curvature_gain if "control" in results else None
    labels = {s.name: s.label for s in specs}
    doc = Report()
    _preamble(doc, specs, status, quick, reading, records, metrics, gain, head)
    paper.claims_section(doc, records)
    paper.uncertainty_section(doc, specs, metrics, exp_names, gain)
    paper.mechanism_section(doc, specs, metrics, figs,
                            lambda fig, name, cap, alt: save_figure(doc, figs, fig, name, cap, alt),
                            reading)  # fmt: skip
    _experiments_section(doc, exp_names, metrics, labels)
    _convergence_section(doc, specs, results, metrics, labels)
    _interpretations_section(doc, specs, metrics, labels)
    extension_section(doc, specs, results, metrics, figs)
    _figures_section(doc, exp_names, results, figs)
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
    from ..simulate import open_result

    results = {}
    metrics: dict[str, dict[str, Any]] = {}
    for s in specs:
        p = out / "runs" / f"{s.name}.nc"
        if p.exists() and status.get(s.name, "").split(":")[0] in ("computed", "reused"):
            results[s.name] = open_result(p)
            metrics[s.name] = results[s.name].metrics()
    return results, metrics


def _preamble(
    doc: Report, specs: Sequence[RunSpec], status: dict[str, str], quick: bool,
    reading: str | None, records: list[dict[str, Any]], metrics: dict[str, dict[str, Any]],
    gain: float | None, head: dict[str, Any],
) -> None:  # fmt: skip
    """Title, mode and provenance (version, hashes, date, machine, run counts, wall time), the
    summary, the contents list and the failed runs."""
    shift = paper.calibration_shift(specs, metrics, gain=gain)
    doc.h(1, "anguilliform reproduction report" + (" — QUICK SMOKE MODE" if quick else ""))
    doc.p(f"mode: **{head['mode']}**; anguilliform {head['anguilliform_version']}; config hash "
          f"`{head['config_hash']}` (the control run); lock hash `{head['lock_hash']}`")  # fmt: skip
    if quick:
        doc.p(
            "QUICK MODE: short runs (3 s, N = 21, no steady-state criterion). These numbers are a smoke test of the pipeline, not results; run `anguilliform reproduce` without --quick for the reproduction."
        )
    doc.p(
        f"anguilliform {__version__}; {_dt.datetime.now().isoformat(timespec='seconds')}; {platform.node()} ({platform.platform()}, {os.cpu_count()} cores, Python {platform.python_version()}); {len(specs)} runs, {sum(v == 'computed' for v in status.values())} computed, {sum(v == 'reused' for v in status.values())} reused, wall time {_WALL} s."
    )
    if reading is not None:
        from .readings import FITTED_LABEL

        doc.p(f"> **Reading `{reading}` applied to every run: {FITTED_LABEL}**, not the spec's "
              "defaults (docs/reproduction.md).")  # fmt: skip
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
    doc: Report, specs: Sequence[RunSpec], results: dict[str, Any],
    metrics: dict[str, dict[str, Any]], labels: dict[str, str],
) -> None:  # fmt: skip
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
    doc: Report, specs: Sequence[RunSpec], metrics: dict[str, dict[str, Any]],
    labels: dict[str, str],
) -> None:  # fmt: skip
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


#: Figures of single experiments: (run, figure of the source), waves always, snapshots too
#: for Figs. 13 and 16.
_EXPERIMENT_FIGURES = (
    ("no_fluid", 12), ("no_taper", 12), ("no_damping", 12), ("no_lv", 13), ("no_lv_half", 13),
    ("no_length", 14), ("no_velocity", 14), ("freq_2hz", 16),
)  # fmt: skip


def _figures_section(doc: Report, exp: list[str], results: dict[str, Any], figs: Path) -> None:
    """The source's figures, redrawn from the run files, each with what to look for."""
    from ..viz import plotting

    doc.h(2, "Figures")

    def save(fig: Any, name: str, caption: str, alt: str | None = None) -> None:
        save_figure(doc, figs, fig, name, caption, alt)

    if "control" in results:
        _control_figures(save, results["control"])
    for n, fig_no in _EXPERIMENT_FIGURES:
        if n not in results:
            continue
        save(plotting.plot_waves(results[n]), f"{n}_waves",
             f"[Fig. {fig_no}] {n}: activation and curvature waves. Compare the slope of the "
             "curvature loci with the control's (ratio in the title).",
             f"Activation bars and loci of maximal curvature of the {n} run over one cycle.")  # fmt: skip
        if fig_no in (13, 16):
            save(plotting.plot_snapshots(results[n]), f"{n}_snapshots",
                 f"[Fig. {fig_no}] {n}: body shapes over the last cycle; compare with the "
                 "control's amplitude and wavelength.",
                 f"Centreline snapshots of the {n} run over one cycle.")  # fmt: skip
    _comparison_figures(save, exp, results)
    _muscle_figures(save)


def _control_figures(save: Any, r: Any) -> None:
    """Figs. 9 and 11 of the control run."""
    from ..viz import plotting

    save(
        plotting.plot_snapshots(r),
        "control_snapshots",
        "[Fig. 9] control: centreline over the last cycle, active segments marked, head "
        "shaded. Look for the amplitude growing from head to tail.",
        "Snapshots of the control swimmer's centreline over one cycle, left and right active "
        "segments in red and blue.",
    )
    save(
        plotting.plot_waves(r),
        "control_waves",
        "[Fig. 11 right] control: activation and curvature waves. Look at the slopes: the "
        "curvature wave is slower than the activation wave.",
        "Activation bars and loci of maximal convex and concave curvature against position and "
        "time over the last cycle of the control run.",
    )
    save(
        plotting.plot_muscles(r),
        "control_muscles",
        "[Fig. 11 left] control: muscle force and length, mid-body and tail. Look for force "
        "rising while the muscle still lengthens (active lengthening) at the tail.",
        "Muscle force and length over two cycles at a mid-body and a tail joint, with "
        "activation bars.",
    )


def _comparison_figures(save: Any, exp: list[str], results: dict[str, Any]) -> None:
    """Figs. 15, 17 and 10: phase lags of every experiment, work, the turn's path."""
    from ..viz import plotting

    lag_runs = [results[n] for n in exp if n in results and n != "no_fluid"]
    if lag_runs:
        save(
            plotting.plot_phase(lag_runs),
            "phase_lags",
            "[Fig. 15] phase lag (activation onset to maximal convex curvature) against "
            "position, all experiments (no_fluid omitted: it does not swim). Look for the rise "
            "from head to tail and compare with the lamprey points.",
            "Phase lag in cycles against position along the body for every experiment, with two "
            "lamprey data points at 24 and 76 percent of the body.",
        )
    work_runs = [results[n] for n in ("control", "no_lv", "no_lv_half") if n in results]
    if work_runs:
        save(
            plotting.plot_work(work_runs),
            "work",
            "[Fig. 17] work per joint over a cycle with and without length/velocity dependence; "
            "work time course at joints 3 and 18. Look at where along the body the muscles do "
            "negative work.",
            "Net muscle work per joint for control, no_lv and no_lv_half, and the work time course "
            "at a head and a tail joint.",
        )
    if "turn" in results:
        save(
            plotting.plot_path(results["turn"]),
            "turn_path",
            "[Fig. 10] turn: path of the centre of mass. Look for a circle of constant radius "
            "(a steady turn).",
            "Path of the centre of mass of the turning swimmer in the plane.",
        )


def _muscle_figures(save: Any) -> None:
    """Figs. 5 and 7: the muscle model alone (computed here, not from run files)."""
    from ..viz import plotting
    from .protocols import isometric, sine

    save(
        plotting.plot_isometric(isometric()),
        "muscle_isometric",
        "[Fig. 5 left] muscle alone: isometric tetanus at three lengths. Look for the "
        "highest force at the middle length.",
        "Muscle stress against time during a 0.36 s tetanus at 2.575, 2.7 and 2.825 mm.",
    )
    save(
        plotting.plot_sine(sine(phases=(0.0, 0.1, 0.3, 0.5))),
        "muscle_sine",
        "[Fig. 5 right, 7] muscle alone: sinusoidal length change at four stimulus phases. "
        "Look at how the force peak shifts with the phase.",
        "Muscle length and force over a sinusoidal length cycle for stimulus phases 0, 0.1, "
        "0.3 and 0.5.",
    )
