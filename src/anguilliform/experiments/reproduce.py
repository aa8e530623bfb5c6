"""`anguilliform reproduce`: every experiment of the source, its figures and an honest report.

Runs are planned as (name, preset, overrides), executed in parallel over local processes, and written
to ``DIR/runs/NAME.nc``. A run file made by the same configuration and package version is reused, so
an interrupted reproduce resumes. Metrics are always recomputed from the run files. The report is
written by :mod:`.reproduce_report`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import as_completed
from pathlib import Path
from typing import Any

from .._version import __version__
from ..config import Config, load_config
from ..driver import ProgressBar
from . import _workers
from .fluid_study import EXPERIMENTS as WATER_EXPERIMENTS
from .paper import extra_runs
from .readings import apply_reading, load_reading
from .reproduce_report import write_report
from .resolution import FINE_N, calibrated_gain, resolution_runs
from .runs import INTERPRETATION_BASES, RunSpec, experiment_names

__all__ = ["INTERPRETATIONS", "plan", "reproduce", "run_all"]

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
QUICK = {"simulation.t_end": 3.0, "simulation.stop": "t_end", "simulation.n_links": 21}

#: Extension (docs/cpg.md): CPG feedback gains, and the entrainment experiment (isolated-notochord
#: analogue: muscles disconnected, the body bent sinusoidally, the CPG sensing it through feedback).
FEEDBACK_GAINS = (-40.0, -20.0, -10.0, -5.0, -2.5, 0.0, 10.0, 20.0)
ENTRAIN_GAINS = (0.0, 20.0, 60.0, 150.0)
ENTRAIN_FREQS = (0.7, 0.8, 0.9, 1.1, 1.2, 1.3, 1.5)
ENTRAIN = {
    "muscle.force_density": 0.0,
    "cpg.forcing_amplitude": 20.0,
    "cpg.forcing_region": 0.0,
    "simulation.t_end": 16.0,
    "simulation.stop": "t_end",
}


def plan(
    quick: bool = False, only: Sequence[str] | None = None, reading: str | None = None
) -> list[RunSpec]:
    """All runs of a reproduction: experiments, convergence study, interpretations, the CPG
    extension, the water-inertia study, calibration sensitivity and mechanism sweeps.

    ``reading``: a reading overlay (``readings/<name>.toml``, fitted to the published ratios)
    applied to every run."""
    base = dict(QUICK) if quick else {}
    runs = [RunSpec(n, n, dict(base), "experiment", n) for n in experiment_names()]
    runs += _convergence_runs(base, quick)
    runs += [
        RunSpec(f"interp_{b}_{i:02d}", b, {**base, **over}, "interpretation", f"{b}: {label}")
        for b in INTERPRETATION_BASES
        for i, (label, over) in enumerate(INTERPRETATIONS)
    ]
    runs += _extension_runs(base, quick)
    runs += [  # the water-inertia study (docs/fluid.md)
        RunSpec(f"combined_{exp}", exp, {**base, "fluid.model": "combined"}, "water", exp)
        for exp in WATER_EXPERIMENTS
    ]
    runs += extra_runs(base, quick)  # calibration sensitivity, mechanism sweeps (paper.py)
    if only:
        unknown = set(only) - {r.name for r in runs}
        if unknown:
            raise ValueError(
                f"--only {','.join(sorted(unknown))}: unknown run(s); experiments are {', '.join(experiment_names())}"
            )
        runs = [r for r in runs if r.name in set(only)]
    if reading is not None:
        runs = _with_reading(runs, reading)
    return runs


def _convergence_runs(base: dict[str, Any], quick: bool) -> list[RunSpec]:
    """The control at finer links and at half the tolerances."""
    control = load_config("control", base)
    ns = (21, 42) if quick else (21, 42, 84)
    runs = [
        RunSpec(
            f"convergence_N{n}",
            "control",
            {**base, "simulation.n_links": n},
            "convergence",
            f"N = {n}",
        )
        for n in ns[1:]
    ]
    runs.append(
        RunSpec(
            "convergence_rtol_half",
            "control",
            {
                **base,
                "simulation.rtol": control.simulation.rtol / 2,
                "simulation.atol": control.simulation.atol / 2,
            },
            "convergence",
            "rtol / 2",
        )
    )
    return runs


def _extension_runs(base: dict[str, Any], quick: bool) -> list[RunSpec]:
    """CPG feedback gains, and the entrainment grid (gain x forcing frequency)."""
    runs = [
        RunSpec(
            f"ext_gain_{g:+g}", "cpg", {**base, "cpg.feedback_gain": g}, "extension", f"gain {g:+g}"
        )
        for g in (FEEDBACK_GAINS if not quick else (-20.0, 0.0, 20.0))
    ]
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
    return runs


def _with_reading(runs: list[RunSpec], reading: str) -> list[RunSpec]:
    """Every run under a reading overlay; the calibration-sensitivity runs scale the reading's
    own c_ζ instead of the shipped one."""
    over = load_reading(reading)
    g0 = load_config("control").muscle.curvature_gain
    g_r = over.get("muscle.curvature_gain", g0)
    runs = [
        RunSpec(
            r.name, r.preset, {**apply_reading(r.preset, over), **r.overrides}, r.group, r.label
        )
        for r in runs
    ]
    for r in runs:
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
    from ..driver import SimulationError, simulate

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
    todo: list[tuple[RunSpec, str]] = []
    for s in specs:
        p = runs_dir / f"{s.name}.nc"
        if _is_current(p, s.config()):
            status[s.name] = "reused"
        else:
            todo.append((s, str(p)))
    jobs = max(1, jobs or os.cpu_count() or 1)
    bar = ProgressBar("reproduce", len(todo)) if progress and todo else None
    try:
        if jobs == 1 or len(todo) <= 1:
            for s, path in todo:
                name, st = _execute(s, path)
                status[name] = st
                if bar:
                    bar.update(advance=1)
        elif todo:
            with _workers.pool(jobs) as pool:
                futs = _workers.submit_all(pool, _execute, todo)
                for f in as_completed(futs):
                    name, st = f.result()
                    status[name] = st
                    if bar:
                        bar.update(advance=1)
    except KeyboardInterrupt as exc:
        # finished runs are on disk and will be reused; a killed run left no current file
        raise _workers.as_interrupted(exc, len(status), len(specs)) from None
    finally:
        if bar:
            bar.close()
    return status


def _resolution(
    out: Path,
    quick: bool,
    only: Sequence[str] | None,
    reading: str | None,
    jobs: int | None,
    progress: bool,
    n_done: int,
    status: dict[str, str],
) -> dict[str, Any]:
    """The claims' experiments at N = 84, recalibrated (:mod:`.resolution`): full runs of the
    defaults only. Returns ``{"computed", "reason", "calibration", "specs"}``; the runs' statuses
    are added to ``status``. A failed calibration is recorded, not fatal."""
    why = (
        "skipped in --quick (smoke mode)"
        if quick
        else "skipped with --only"
        if only
        else "skipped with --reading (the N = 84 calibration is of the defaults)"
        if reading is not None
        else None
    )
    if why is not None:
        return {"computed": False, "reason": why, "calibration": None, "specs": []}
    try:
        cal = calibrated_gain(out / "runs")
    except KeyboardInterrupt as exc:
        raise _workers.as_interrupted(exc, n_done, n_done + 1) from None
    except Exception as exc:  # a calibration that fails (no bracket, a failed run) is reported
        reason = f"the N = {FINE_N} calibration failed: {type(exc).__name__}: {exc}"
        return {"computed": False, "reason": reason, "calibration": None, "specs": []}
    fine = resolution_runs(cal["curvature_gain"])
    status.update(run_all(fine, out, jobs, progress))
    return {"computed": True, "reason": "", "calibration": cal, "specs": fine}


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
    _workers.start_method()  # ANGUILLIFORM_START_METHOD checked before any work (a ConfigError)
    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--output {str(out)!r}: {exc.strerror or exc}") from None
    status = run_all(specs, out, jobs, progress)
    resolution = _resolution(out, quick, only, reading, jobs, progress, len(specs), status)
    specs = [*specs, *resolution.pop("specs")]
    try:
        if any(s.group == "extension" for s in specs):  # the report's perturbation experiment
            from .perturbation import cached_perturbations

            cached_perturbations(out / "runs" / "perturbation.json")
        metrics = write_report(specs, out, status, quick, t0, reading, resolution)
    except KeyboardInterrupt as exc:
        raise _workers.as_interrupted(exc, len(status), len(specs)) from None
    return {"status": status, "metrics": metrics}
