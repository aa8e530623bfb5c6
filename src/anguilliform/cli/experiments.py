"""The commands that run many simulations: ``calibrate``, ``reproduce``, ``sweep``,
``sweep-report``, ``readings-search`` and ``what-would-it-take`` (each a thin call of an ``experiments`` function)."""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path
from typing import Annotated

import typer

from ._common import (
    LocalJobsOpt,
    ReadingOpt,
    SchedulerOpt,
    SetOpt,
    fail,
    fail_write,
    flag,
    out,
    parse_sets,
    plain,
    ranged,
    reading_overrides_for,
    some_failed,
    warnings_to_stderr,
)

OutDirOpt = Annotated[Path, typer.Option("-o", "--output", help="output directory")]


def calibrate_cmd(
    preset: Annotated[
        str, typer.Argument(help="preset name or TOML file whose c_zeta to find")
    ] = "control",
    set_: SetOpt = None,
    n_links: Annotated[
        int | None, ranged("--n-links", lo=2, hi=2000, kind=int, help="number of links N")
    ] = None,
    target: Annotated[
        float, ranged("--target", lo=0.01, hi=10.0, help="control wave-speed ratio to reach")
    ] = 0.78,
    lo: Annotated[float, typer.Option(help="lower end of the c_zeta bracket")] = 5.0,
    hi: Annotated[float, typer.Option(help="upper end of the c_zeta bracket")] = 60.0,
) -> None:
    """Find the curvature gain c_zeta that gives the control ratio (spec §7), by root finding.

    Without arguments: the control case, as shipped. With a preset, --set or --n-links: c_zeta
    recalibrated for a modified body or a finer chain (the same target ratio).
    """
    from ..config import load_config
    from ..experiments.calibrate import calibrate

    if not 0 < lo < hi:
        fail(f"--lo = {lo}, --hi = {hi}: need 0 < lo < hi")
    overrides = _calibration_overrides(preset, set_, n_links)
    shipped = load_config(preset, overrides).muscle.curvature_gain
    try:
        res = calibrate(preset, target=target, bracket=(lo, hi), overrides=overrides or None)
    except ValueError as exc:
        fail(str(exc))
    m = res.metrics
    out.print(f"c_zeta = {res.curvature_gain:.6g}  (shipped default: {shipped:.6g})")
    out.print(
        f"{preset}: ratio {m['wave_speed_ratio']:.4f}, swim speed {m['swim_speed']:.4f} BL/s "
        f"(published 0.40), slip {m['slip']:.4f} (published 0.51), {len(res.evaluations)} runs",
        highlight=False,
    )
    given = "".join(f" --set {k}={v}" for k, v in overrides.items())
    out.print(
        f"To use it: anguilliform run {preset}{given} --set muscle.curvature_gain={res.curvature_gain:.6g}",
        markup=False,
        highlight=False,
    )
    if preset == "control" and not overrides:
        out.print(
            f"To ship it, set `curvature_gain = {res.curvature_gain:.6g}` in the [muscle] section of "
            "src/anguilliform/presets/control.toml (every experiment preset extends control).",
            markup=False,
            highlight=False,
        )


def _calibration_overrides(
    preset: str, sets: list[str] | None, n_links: int | None
) -> dict[str, object]:
    """The --set and --n-links overrides, checked now (exit 2 before any run); c_zeta itself is
    what calibrate finds, never given."""
    from ..config import ConfigError, load_config

    overrides: dict[str, object] = dict(parse_sets(sets))
    if n_links is not None:
        overrides["simulation.n_links"] = n_links
    if "muscle.curvature_gain" in overrides:
        fail("--set muscle.curvature_gain: that is what calibrate finds; leave it out")
    try:
        load_config(preset, overrides)
    except ConfigError as exc:
        fail(str(exc))
    return overrides


def _process_start() -> float:
    """``time.perf_counter()`` at this process's start (interpreter start-up and imports included)."""
    try:
        import psutil  # a dependency of distributed

        return time.perf_counter() - max(0.0, time.time() - psutil.Process().create_time())
    except Exception:  # no psutil, or no process table: count from now
        return time.perf_counter()


def reproduce_cmd(
    output: OutDirOpt = Path("reproduction"),
    jobs: Annotated[
        int | None,
        ranged("--jobs", "-j", lo=1, hi=1024, kind=int, help="parallel processes (default: cores)"),
    ] = None,
    quick: Annotated[bool, flag("--quick", help="smoke mode: short runs, N = 21")] = False,
    only: Annotated[str | None, typer.Option("--only", help="comma-separated run names")] = None,
    reading: ReadingOpt = None,
) -> None:
    """Rerun every experiment of the source and write report.md, report.html, metrics.json.

    Ctrl-C (exit 130) or SIGTERM (exit 143) stops the runs in flight; finished runs are kept and a
    rerun of the same command reuses them.
    """
    from ..experiments._workers import Interrupted, interrupts
    from ..experiments.reproduce import reproduce

    started = _process_start()
    if reading is not None:
        reading_overrides_for("control", reading)  # validates the name
    with interrupts():
        try:
            res = reproduce(
                output,
                jobs=jobs,
                quick=quick,
                only=only.split(",") if only else None,
                progress=sys.stderr.isatty(),
                started=started,
                **({"reading": reading} if reading else {}),
            )
        except ValueError as exc:
            fail(str(exc))
        except OSError as exc:
            fail_write(exc, output)
        except Interrupted as exc:
            if exc.total == 0:
                fail(f"interrupted ({exc.signal_name}) before any run started", exc.exit_code)
            where = "while writing the report" if exc.done == exc.total else ""
            fail(
                plain(
                    f"interrupted ({exc.signal_name}){' ' + where if where else ''}: "
                    f"{exc.done} of {exc.total} runs done, kept in {output / 'runs'}; rerun the "
                    "same command to resume"
                ),
                exc.exit_code,
            )
    st = res["status"]
    failed = [k for k, v in st.items() if v.startswith("failed")]
    out.print(
        f"{len(st)} runs: {sum(v == 'computed' for v in st.values())} computed, "
        f"{sum(v == 'reused' for v in st.values())} reused, {len(failed)} failed "
        f"in {time.perf_counter() - started:.0f} s"
    )
    out.print(f"wrote {output / 'report.md'}, {output / 'report.html'}, {output / 'metrics.json'}")
    some_failed(len(failed), len(st), "runs", f"{output / 'report.md'}, Failed runs")


def sweep_cmd(
    spec: Annotated[str, typer.Argument(help="sweep TOML file, or a shipped sweep name")],
    output: OutDirOpt = Path("sweep"),
    jobs: LocalJobsOpt = None,
    scheduler: SchedulerOpt = None,
    keep_runs: Annotated[bool, flag("--keep-runs", help="keep every run's NetCDF file")] = False,
    overwrite: Annotated[
        bool,
        flag(
            "--overwrite",
            help="the output directory holds a sweep of another specification: discard it and start over",
        ),
    ] = False,
    reading: ReadingOpt = None,
) -> None:
    """Run a parameter sweep; resumes where a previous run of the same command stopped.

    Ctrl-C (exit 130) or SIGTERM (exit 143) stops the workers and keeps every finished run: rerun
    the same command to resume.
    """
    from ..config import ConfigError
    from ..experiments._workers import Interrupted, interrupts
    from ..experiments.sweep import load_sweep, run_sweep

    warnings_to_stderr("anguilliform.experiments.sweep")
    with interrupts():
        try:
            sp = load_sweep(spec)
            if reading is not None:  # the reading under the sweep's own fixed keys and points
                sp = dataclasses.replace(
                    sp, fixed={**reading_overrides_for(sp.base, reading), **sp.fixed}
                )
            c = run_sweep(
                sp,
                output,
                jobs=jobs,
                scheduler=scheduler,
                keep_runs=keep_runs,
                progress=sys.stderr.isatty(),
                overwrite=overwrite,
            )
        except ConfigError as exc:
            fail(str(exc))
        except OSError as exc:
            fail_write(exc, output)
        except Interrupted as exc:
            if exc.total == 0:  # before the points were counted, or while writing the table
                fail(
                    f"interrupted ({exc.signal_name}); every finished point is kept in "
                    f"{output / 'journal.jsonl'}: rerun the same command to resume",
                    exc.exit_code,
                )
            fail(
                plain(
                    f"interrupted ({exc.signal_name}): {exc.done} of {exc.total} points done, "
                    f"kept in {output / 'journal.jsonl'} and {output / 'results.nc'}; rerun the "
                    "same command to resume"
                ),
                exc.exit_code,
            )
    out.print(
        f"{c['total']} points: {c['computed']} computed now, {c['ok']} ok, {c['failed']} failed "
        f"-> {output / 'results.nc'}"
    )
    if c["unsteady"]:
        out.print(
            f"{c['unsteady']} of {c['ok']} ok points are not steady (transient metrics: "
            "column metric.steady = 0; sweep-report draws them hollow and leaves them out of "
            "the Sobol' indices)"
        )
    some_failed(c["failed"], c["total"], "points", f"{output / 'results.nc'}, its error column")


def sweep_report_cmd(
    directory: Annotated[Path, typer.Argument(help="sweep output directory")],
    metrics: Annotated[
        str | None,
        typer.Option(
            help="comma-separated metric names [default: wave_speed_ratio,swim_speed,slip,work_net]"
        ),
    ] = None,
    include_transients: Annotated[
        bool,
        flag(
            "--include-transients",
            help="keep the points that did not swim steadily in the Sobol' indices (default: "
            "left out)",
        ),
    ] = False,
) -> None:
    """Response plots, heat maps and Sobol' indices of a finished sweep; counts the points that
    did not swim steadily (transient metrics), draws them hollow and leaves them out of the
    Sobol' indices unless --include-transients."""
    from ..config import ConfigError
    from ..experiments.sweep import sweep_report, unsteady_count

    if not (directory / "results.nc").exists():
        fail(f"{directory}: no results.nc (run `anguilliform sweep` first)")
    names = None if metrics is None else [m.strip() for m in metrics.split(",") if m.strip()]
    try:
        path = sweep_report(directory, names, include_transients=include_transients)
    except ConfigError as exc:
        fail(str(exc))
    out.print(f"wrote {path}")
    n, of = unsteady_count(directory)
    if n:
        out.print(
            f"{n} of {of} ok points are not steady: "
            + ("kept in" if include_transients else "left out of")
            + " the Sobol' indices (a Sobol' design)"
        )


def readings_search_cmd(
    output: OutDirOpt = Path("readings"),
    quick: Annotated[
        bool, flag("--quick", help="the §10 readings alone and 4 space-filling points")
    ] = False,
    jobs: LocalJobsOpt = None,
    scheduler: SchedulerOpt = None,
    limit: Annotated[
        int | None, typer.Option("--limit", help="run only the first N readings (resumable)")
    ] = None,
    ship: Annotated[
        Path | None,
        typer.Option("--ship", help="write the best readings' overlays into this directory"),
    ] = None,
) -> None:
    """Recalibrate every reading of the source and hold it to the claims (fitted, not defaults)."""
    from ..experiments.readings import readings_search, search_report

    c = readings_search(
        output,
        quick=quick,
        jobs=jobs,
        scheduler=scheduler,
        limit=limit,
        progress=sys.stderr.isatty(),
    )
    if ship is not None:
        search_report(output, quick=quick, overlay_dir=ship)
    out.print(
        f"{c['total']} readings: {c['computed']} computed now, {c['ok']} ok, "
        f"{c['failed']} failed -> {output / 'readings.md'}"
    )
    some_failed(c["failed"], c["total"], "readings", f"{output / 'readings.md'}")


def what_would_it_take_cmd(
    output: OutDirOpt = Path("what-would-it-take"),
    jobs: LocalJobsOpt = None,
    scheduler: SchedulerOpt = None,
    limit: Annotated[
        int | None,
        ranged("--limit", lo=1, hi=1000, kind=int, help="run only the first N changes (resumable)"),
    ] = None,
) -> None:
    """For each claim the defaults miss: the one-parameter and reading changes, each recalibrated,
    that move it towards the published value, and what each costs the other claims (a measurement:
    the defaults stay). Resumes from DIR/journal.jsonl; writes DIR/what_would_it_take.{md,json,csv,png}.
    """
    from ..config import ConfigError
    from ..experiments._workers import Interrupted, interrupts
    from ..experiments.what_it_takes_report import what_would_it_take

    with interrupts():
        try:
            c = what_would_it_take(
                output, jobs=jobs, scheduler=scheduler, limit=limit, progress=sys.stderr.isatty()
            )
        except (ConfigError, ValueError) as exc:
            fail(str(exc))
        except OSError as exc:
            fail_write(exc, output)
        except Interrupted as exc:
            fail(
                f"interrupted ({exc.signal_name}): {exc.done} of {exc.total} changes done, kept "
                f"in {output / 'journal.jsonl'}; rerun the same command to resume",
                exc.exit_code,
            )
    out.print(
        f"{c['total']} changes: {c['computed']} computed now, {c['ok']} ok, {c['failed']} failed "
        f"-> {output / 'what_would_it_take.md'}"
    )
    some_failed(c["failed"], c["total"], "changes", f"{output / 'what_would_it_take.md'}")
