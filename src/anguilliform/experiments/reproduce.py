"""`anguilliform reproduce`: every experiment of the source, its figures and an honest report.

Runs are planned as (name, preset, overrides), executed in parallel over local processes, and written
to ``DIR/runs/NAME.nc``. A run file made by the same configuration and package version is reused, so
an interrupted reproduce resumes. Metrics are always recomputed from the run files.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
from collections.abc import Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..config import Config, list_presets, load_config
from . import _workers
from .report import Report

__all__ = ["INTERPRETATIONS", "PUBLISHED", "RunSpec", "plan", "reproduce"]

#: Published control values (experiments.md).
PUBLISHED = {
    "wave_speed_ratio": 0.78,
    "curvature_wave_speed": 0.78,
    "swim_speed": 0.40,
    "slip": 0.51,
}
LAMPREY = {"phase_lag_24": 0.10, "phase_lag_76": 0.23}

#: Named alternatives of spec §10, one at a time (label, overrides).
INTERPRETATIONS: list[tuple[str, dict[str, Any]]] = [
    ("c_T = 2.7 (as printed)", {"fluid.tangential_coefficient": 2.7}),
    ("tangential law |v_par|^1/2 v_par", {"fluid.tangential_law": "tangential_velocity"}),
    ("stiffness a b^3", {"body.stiffness_scaling": "ab3"}),
    ("damping a b0 b^2", {"body.damping_scaling": "ab2"}),
    ("link inertia as printed", {"body.link_inertia": "printed"}),
    ("alpha labels of (S 35)", {"muscle.alpha_labels": "S35"}),
    ("strain scale 0.6", {"muscle.strain_scale": 0.6}),
    ("muscle arm w = b", {"muscle.arm": "full_width"}),
    ("P0 scaled with a b", {"muscle.stress_scaling": "area"}),
    ("damping on phi-dot", {"body.damping_target": "absolute"}),
    (
        "(S 35) labels + strain scale 0.6",
        {"muscle.alpha_labels": "S35", "muscle.strain_scale": 0.6},
    ),
]
INTERPRETATION_BASES = ("control", "no_damping", "no_velocity")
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
QUICK = {"simulation.t_end": 3.0, "simulation.stop": "t_end", "simulation.n_links": 21}

#: Extension (issue 8): CPG feedback gains, and the entrainment experiment (isolated-notochord
#: analogue: muscles disconnected, the body bent sinusoidally, the CPG sensing it through feedback).
FEEDBACK_GAINS = (-40.0, -20.0, -10.0, -5.0, -2.5, 0.0, 10.0, 20.0)
ENTRAIN_GAINS = (0.0, 20.0, 60.0, 150.0)
ENTRAIN_FREQS = (0.7, 0.8, 0.9, 1.1, 1.2, 1.3, 1.5)
ENTRAIN = {"muscle.force_density": 0.0, "cpg.forcing_amplitude": 20.0, "cpg.forcing_region": 0.0,
           "simulation.t_end": 16.0, "simulation.stop": "t_end"}  # fmt: skip


@dataclass(frozen=True)
class RunSpec:
    name: str  # file stem in DIR/runs
    preset: str
    overrides: dict[str, Any] = field(default_factory=dict)
    group: str = "experiment"  # experiment | convergence | interpretation
    label: str = ""

    def config(self) -> Config:
        return load_config(self.preset, self.overrides)


def experiment_names() -> list[str]:
    """The control case and every experiment preset (those that extend control)."""
    names = [n for n in list_presets() if n not in ("prescribed",)]
    return [
        "control",
        *sorted(n for n in names if n != "control" and load_config(n).drive.kind == "muscle"),
    ]


def plan(
    quick: bool = False, only: Sequence[str] | None = None, reading: str | None = None
) -> list[RunSpec]:
    """All runs of a reproduction: experiments, convergence study, interpretations.

    ``reading``: a reading overlay (``readings/<name>.toml``, fitted to the published ratios)
    applied to every run."""
    base = dict(QUICK) if quick else {}
    runs = [RunSpec(n, n, dict(base), "experiment", n) for n in experiment_names()]
    control = load_config("control", base)
    ns = (21, 42) if quick else (21, 42, 84)
    for n in ns[1:]:
        runs.append(
            RunSpec(
                f"convergence_N{n}",
                "control",
                {**base, "simulation.n_links": n},
                "convergence",
                f"N = {n}",
            )
        )
    runs.append(RunSpec("convergence_rtol_half", "control",
                        {**base, "simulation.rtol": control.simulation.rtol / 2,
                         "simulation.atol": control.simulation.atol / 2}, "convergence", "rtol / 2"))  # fmt: skip
    for b in INTERPRETATION_BASES:
        for i, (label, over) in enumerate(INTERPRETATIONS):
            runs.append(
                RunSpec(
                    f"interp_{b}_{i:02d}", b, {**base, **over}, "interpretation", f"{b}: {label}"
                )
            )
    for g in FEEDBACK_GAINS if not quick else (-20.0, 0.0, 20.0):
        runs.append(
            RunSpec(
                f"ext_gain_{g:+g}",
                "cpg",
                {**base, "cpg.feedback_gain": g},
                "extension",
                f"gain {g:+g}",
            )
        )
    for g in ENTRAIN_GAINS if not quick else (0.0, 60.0):
        for f in ENTRAIN_FREQS if not quick else (0.8, 1.5):
            over = {**ENTRAIN, "cpg.feedback_gain": g, "cpg.forcing_frequency": f}
            if quick:
                over["simulation.t_end"] = 6.0
            runs.append(
                RunSpec(
                    f"ext_entrain_g{g:g}_f{f:g}",
                    "cpg",
                    over,
                    "entrainment",
                    f"gain {g:g}, {f:g} Hz",
                )
            )
    from .fluid_study import EXPERIMENTS as WATER_EXPERIMENTS

    for exp in WATER_EXPERIMENTS:  # the water-inertia study (issue 14, docs/fluid.md)
        runs.append(
            RunSpec(f"combined_{exp}", exp, {**base, "fluid.model": "combined"}, "water", exp)
        )
    from .paper import extra_runs

    runs += extra_runs(base, quick)  # calibration sensitivity, mechanism sweeps (issue 13)
    if only:
        unknown = set(only) - {r.name for r in runs}
        if unknown:
            raise ValueError(
                f"--only {','.join(sorted(unknown))}: unknown run(s); experiments are {', '.join(experiment_names())}"
            )
        runs = [r for r in runs if r.name in set(only)]
    if reading is not None:
        from .readings import apply_reading, load_reading

        over = load_reading(reading)
        g0 = load_config("control").muscle.curvature_gain
        g_r = over.get("muscle.curvature_gain", g0)
        runs = [RunSpec(r.name, r.preset, {**apply_reading(r.preset, over), **r.overrides}, r.group,
                        r.label) for r in runs]  # fmt: skip
        for r in runs:  # the calibration-sensitivity runs scale the reading's own c_ζ
            if r.group == "calibration":
                f = r.overrides["muscle.curvature_gain"] / g0
                r.overrides["muscle.curvature_gain"] = round(g_r * f, 6)
    return runs


def _is_current(path: Path, cfg: Config) -> bool:
    import xarray as xr

    if not path.exists():
        return False
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            a = ds.attrs
            return (
                a.get("config") == cfg.to_toml()
                and a.get("anguilliform_version") == __version__
                and int(a.get("status", -1)) == 0
            )
    except (OSError, ValueError):
        return False


def _execute(spec: RunSpec, path: str) -> tuple[str, str]:
    from ..simulate import SimulationError, simulate

    try:
        simulate(spec.config(), output=path)
    except SimulationError as exc:
        return spec.name, f"failed: {exc}"
    return spec.name, "computed"


def run_all(
    specs: Sequence[RunSpec], out: Path, jobs: int | None = None, progress: bool = True
) -> dict[str, str]:
    """Run (or reuse) every spec; returns {name: "computed" | "reused" | "failed: ..."}."""
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    status: dict[str, str] = {}
    todo = []
    for s in specs:
        p = runs_dir / f"{s.name}.nc"
        if _is_current(p, s.config()):
            status[s.name] = "reused"
        else:
            todo.append((s, str(p)))
    jobs = max(1, jobs or os.cpu_count() or 1)
    bar = None
    if progress and todo:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeRemainingColumn,
        )

        bar = Progress(
            TextColumn("reproduce"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn()
        )
        task = bar.add_task("runs", total=len(todo))
        bar.start()
    try:
        if jobs == 1 or len(todo) <= 1:
            for s, p in todo:
                name, st = _execute(s, p)
                status[name] = st
                if bar:
                    bar.advance(task)
        elif todo:
            with _workers.pool(jobs) as pool:
                futs = _workers.submit_all(pool, _execute, todo)
                for f in as_completed(futs):
                    name, st = f.result()
                    status[name] = st
                    if bar:
                        bar.advance(task)
    except KeyboardInterrupt as exc:
        # finished runs are on disk and will be reused; a killed run left no current file
        raise _workers.as_interrupted(exc, len(status), len(specs)) from None
    finally:
        if bar:
            bar.stop()
    return status


# ---- report -----------------------------------------------------------------------------------


#: The report is markdown, rendered to HTML by markdown-it-py (anguilliform.experiments.report).
_Doc = Report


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
        [labels.get(n, n)] + [_fmt(metrics[n], k, f) for k, _, f in TABLE_KEYS]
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

    from ..simulate import open_result
    from ..viz import plotting

    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    results = {}
    metrics: dict[str, dict[str, Any]] = {}
    for s in specs:
        p = out / "runs" / f"{s.name}.nc"
        if p.exists() and status.get(s.name, "").split(":")[0] in ("computed", "reused"):
            results[s.name] = open_result(p)
            metrics[s.name] = results[s.name].metrics()
    (out / "metrics.json").write_text(json.dumps(metrics, indent=1, default=float))
    from . import paper

    exp_names = [s.name for s in specs if s.group == "experiment"]
    records = paper.write_paper_json(out, {n: metrics[n] for n in exp_names if n in metrics})
    gain = results["control"].config.muscle.curvature_gain if "control" in results else None
    shift = paper.calibration_shift(specs, metrics, gain=gain)
    labels = {s.name: s.label for s in specs}
    doc = _Doc()
    doc.h(1, "anguilliform reproduction report" + (" — QUICK SMOKE MODE" if quick else ""))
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

    paper.claims_section(doc, records)
    paper.uncertainty_section(doc, specs, metrics, exp_names, gain)
    paper.mechanism_section(doc, specs, metrics, figs,
                            lambda fig, name, cap, alt: _save_figure(doc, figs, fig, name, cap, alt),
                            reading)  # fmt: skip

    exp = [s.name for s in specs if s.group == "experiment"]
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

    conv = ["control"] + [s.name for s in specs if s.group == "convergence"]
    if len(conv) > 1 and "control" in metrics:
        doc.h(2, "Convergence (control)")
        labels2 = {
            **labels,
            "control": f"N = {results['control'].config.simulation.n_links}, rtol {results['control'].config.simulation.rtol:g}",
        }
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

    interp = [s.name for s in specs if s.group == "interpretation"]
    if interp:
        doc.h(2, "Interpretations (spec §10), one at a time")
        for b in INTERPRETATION_BASES:
            names = [b] + [n for n in interp if n.startswith(f"interp_{b}_")]
            labels3 = {**labels, b: f"{b}: defaults"}
            doc.h(3, b)
            doc.table(
                ["reading"] + [h for _, h, _ in TABLE_KEYS], _metric_rows(names, metrics, labels3)
            )

    _extension(doc, specs, results, metrics, figs)

    doc.h(2, "Figures")

    def save(fig: Any, name: str, caption: str, alt: str | None = None) -> None:
        _save_figure(doc, figs, fig, name, caption, alt)

    if "control" in results:
        r = results["control"]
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
    for n, fig_no in (
        ("no_fluid", 12),
        ("no_taper", 12),
        ("no_damping", 12),
        ("no_lv", 13),
        ("no_lv_half", 13),
        ("no_length", 14),
        ("no_velocity", 14),
        ("freq_2hz", 16),
    ):
        if n in results:
            save(
                plotting.plot_waves(results[n]),
                f"{n}_waves",
                f"[Fig. {fig_no}] {n}: activation and curvature waves. Compare the slope of the "
                "curvature loci with the control's (ratio in the title).",
                f"Activation bars and loci of maximal curvature of the {n} run over one cycle.",
            )
            if fig_no in (13, 16):
                save(
                    plotting.plot_snapshots(results[n]),
                    f"{n}_snapshots",
                    f"[Fig. {fig_no}] {n}: body shapes over the last cycle; compare with the "
                    "control's amplitude and wavelength.",
                    f"Centreline snapshots of the {n} run over one cycle.",
                )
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
    _water(doc, specs, results, metrics, figs)
    doc.h(2, "Configuration of the control run")
    if "control" in results:
        doc.code(results["control"].config.to_toml(), "toml")
    wall = f"{time.perf_counter() - started:.0f}"
    doc.blocks = [x.replace(_WALL, wall) for x in doc.blocks]
    doc.write(out, "anguilliform reproduction report")
    return metrics


#: Placeholder for the wall time, filled in just before the report is written.
_WALL = "@@WALL_TIME@@"


def _water(doc: _Doc, specs: Sequence[RunSpec], results: dict, metrics: dict, figs: Path) -> None:
    """The water-inertia section (issue 14): every experiment under the resistive and the combined
    (resistive + Lighthill reactive) fluid, the phase-lag figure and the answer (docs/fluid.md)."""
    from .fluid_study import KEYS, answer, figure, markdown_table

    pairs = [s for s in specs if s.group == "water" and s.name in metrics and s.label in metrics]
    if not pairs:
        return
    table = {
        s.label: {
            model: {k: metrics[name].get(k) for k in (*KEYS, "steady_reached")}
            for model, name in (("resistive", s.label), ("combined", s.name))
        }
        for s in pairs
    }
    doc.h(2, "Water inertia: resistive vs combined fluid (beyond the source)")
    doc.p(
        "The source names Taylor's resistive forces, which leave out the water's inertia, as its "
        "model's main shortcoming. `fluid.model = \"combined\"` adds Lighthill's reactive "
        "(added-mass) forces, C_a ρ_f π a² per unit length, as inertia in the equations of motion "
        "(docs/fluid.md, docs/model.md (R 1)–(R 9)); c_ζ is the control's, not recalibrated."
    )
    doc.p(markdown_table(table))
    doc.p(answer(table))
    if "control" in results and "combined_control" in results:
        figure(
            {"resistive": results["control"], "combined": results["combined_control"]},
            figs / "water_phase_lag.png",
        )
        doc.img(
            "figures/water_phase_lag.png",
            "Phase lag (activation onset to maximal convex curvature) along the body, control "
            "under the resistive and the combined fluid, with the lamprey's values. Look at "
            "whether the combined curve moves towards the lamprey's points.",
            "Phase lag against position for the two fluid models and the lamprey data.",
        )


def _save_figure(
    doc: _Doc, figs: Path, fig: Any, name: str, caption: str, alt: str | None = None
) -> None:
    """Write ``figs/name.png``, close the figure, and link it in the report (caption, alt text)."""
    import matplotlib.pyplot as plt

    fig.savefig(figs / f"{name}.png", dpi=110)
    plt.close(fig)
    doc.img(f"figures/{name}.png", caption, alt)


def cpg_frequency(res: Any, window: float = 4.0) -> float:
    """Mean oscillator frequency over the last ``window`` seconds (Hz)."""
    ds = res.dataset
    t = ds["time"].values
    th = ds["cpg_phase"].values[:, ds["has_muscle"].values > 0]
    t0 = max(t[0], t[-1] - window)
    d = np.array([c[-1] - np.interp(t0, t, c) for c in th.T])
    return float(d.mean() / (2 * np.pi * (t[-1] - t0)))


def _extension(
    doc: _Doc, specs: Sequence[RunSpec], results: dict, metrics: dict, figs: Path
) -> None:
    """Extension section: CPG with edge-cell feedback (docs/cpg.md)."""
    import matplotlib.pyplot as plt

    from ..viz import plotting

    gains = [s for s in specs if s.group == "extension" and s.name in results]
    ent = [s for s in specs if s.group == "entrainment" and s.name in results]
    if not gains and not ent:
        return
    doc.h(2, "Extension: central pattern generator with edge-cell feedback")
    doc.p(
        "A chain of phase oscillators drives the muscles (docs/cpg.md). Without feedback it reproduces the control activation exactly; the feedback gain g (rad/s per unit strain) couples the sensed curvature back to the phases."
    )
    if gains:
        rows = []
        for s in gains:
            m = metrics[s.name]
            rows.append([s.label, f"{m['wave_speed_ratio']:.3f}", f"{m['activation_wave_speed']:.3f}", f"{m['swim_speed']:.3f}",
                         f"{m['phase_lag_24']:.3f}", f"{m['phase_lag_76']:.3f}", f"{1e3 * m['work_net']:.4f}", f"{m['cpg_frequency']:.3f}"])  # fmt: skip
        doc.table(
            [
                "feedback",
                "ratio",
                "activation wave (BL/s)",
                "U (BL/s)",
                "lag 24 %",
                "lag 76 %",
                "W net (mJ)",
                "CPG f (Hz)",
            ],
            rows,
        )
        best = min(
            gains,
            key=lambda s: (
                (metrics[s.name]["phase_lag_24"] - 0.10) ** 2
                + (metrics[s.name]["phase_lag_76"] - 0.23) ** 2
            ),
        )
        doc.p(f"Closest to the lamprey lags (0.10 at 24 %, 0.23 at 76 %): {best.label}.")
        fig = plotting.plot_phase([results[s.name] for s in gains], labels=[s.label for s in gains])
        _save_figure(doc, figs, fig, "ext_phase_lags",
                     "Phase-lag profiles for a range of feedback gains, with the lamprey data. Look "
                     "for the gain whose profile passes closest to the lamprey points.",
                     "Phase lag against position for several CPG feedback gains.")  # fmt: skip
    if ent:
        gs = sorted({s.overrides["cpg.feedback_gain"] for s in ent})
        fs = sorted({s.overrides["cpg.forcing_frequency"] for s in ent})
        rows = []
        fig, ax = plt.subplots(figsize=(6, 4))
        for g in gs:
            row, locked = [f"g = {g:g}"], []
            for f in fs:
                s = next(
                    (
                        x
                        for x in ent
                        if x.overrides["cpg.feedback_gain"] == g
                        and x.overrides["cpg.forcing_frequency"] == f
                    ),
                    None,
                )
                if s is None:
                    row.append("–")
                    continue
                fc = cpg_frequency(results[s.name])
                ok = abs(fc - f) < 0.01 * f
                row.append(f"{fc:.3f}{' (locked)' if ok else ''}")
                if ok:
                    locked.append(f)
            rows.append(row)
            ax.plot(locked, [g] * len(locked), "s", ms=8)
        doc.table(["feedback gain"] + [f"forcing {f:g} Hz" for f in fs], rows)
        ax.set_xlabel("forcing frequency (Hz)")
        ax.set_ylabel("feedback gain (rad/s per unit strain)")
        ax.set_title("entrainment: forcing frequencies at which the CPG locks", fontsize=9)
        fig.tight_layout()
        _save_figure(doc, figs, fig, "ext_entrainment",
                     "Entrainment range of the CPG (muscles disconnected, body bent sinusoidally) "
                     "against feedback gain. Look for the range widening with the gain.",
                     "Markers at the forcing frequencies where the CPG locks, one row per gain.")  # fmt: skip
    if gains:
        from .perturbation import perturbation

        doc.h(3, "Perturbation: a lateral push mid-swim")
        doc.p(
            "At t = 8 s the front quarter of the body gets an extra yaw rate of 3 rad/s. Recovery time: "
            "until every later cycle's tail amplitude is within 2 % of the unpushed continuation "
            "(computed at report time from fresh runs, not cached)."
        )
        rows = []
        fig, ax = plt.subplots(figsize=(6, 4))
        for g in (0.0, 20.0, -20.0):
            r = perturbation(g)
            rec = f"{r['recovery_time_s']:.0f} s" if r["recovered"] else "not recovered"
            rows.append([f"{g:+g}", rec])
            ax.plot(
                r["cycle_end"],
                r["tail_amplitude"] / r["tail_amplitude_unpushed"],
                "-o",
                ms=3,
                label=f"g = {g:+g}",
            )
        doc.table(["feedback gain", "recovery time"], rows)
        ax.axhspan(0.98, 1.02, color="0.9")
        ax.set_xlabel("end of cycle (s)")
        ax.set_ylabel("tail amplitude / unpushed")
        ax.legend(fontsize=7)
        fig.tight_layout()
        _save_figure(doc, figs, fig, "ext_perturbation",
                     "Recovery of the tail amplitude after a lateral push, with and without "
                     "feedback. Look for how fast each curve returns to the grey 2 % band.",
                     "Tail amplitude relative to the unpushed run against time for three gains.")  # fmt: skip


def reproduce(
    out: Path,
    *,
    jobs: int | None = None,
    quick: bool = False,
    only: Sequence[str] | None = None,
    progress: bool = True,
    started: float | None = None,
    reading: str | None = None,
) -> dict[str, Any]:
    """Plan, run (or reuse) and report. Returns {"status": ..., "metrics": ...}.

    ``started``: ``time.perf_counter()`` at the start of the command (default: now), for the
    report's wall time. Raises ValueError for an unusable ``out`` or ``only`` before any run, and
    :class:`anguilliform.experiments._workers.Interrupted` on Ctrl-C or SIGTERM (finished runs are kept).
    """
    import time

    t0 = time.perf_counter() if started is None else started
    if out.exists() and not out.is_dir():
        raise ValueError(f"--output {str(out)!r}: exists and is not a directory")
    specs = plan(quick, only, reading)
    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--output {str(out)!r}: {exc.strerror or exc}") from None
    status = run_all(specs, out, jobs, progress)
    try:
        metrics = write_report(specs, out, status, quick, t0, reading)
    except KeyboardInterrupt as exc:
        raise _workers.as_interrupted(exc, len(status), len(specs)) from None
    return {"status": status, "metrics": metrics}
