"""Command-line interface: a thin layer over the library (style.md §11).

Exit status: 0 success, 1 simulation failure (partial results are written), 2 invalid input,
130 (SIGINT) or 143 (SIGTERM): `run` interrupted (partial result written).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Annotated, Any, NoReturn

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from .config import ConfigError, list_presets, load_config

app = typer.Typer(add_completion=False, no_args_is_help=True)
err = Console(stderr=True)
out = Console()


def fail(message: str, code: int = 2) -> NoReturn:
    """Print a clear message on stderr (no traceback) and exit."""
    err.print(f"[bold red]error:[/] {message}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def parse_sets(sets: list[str] | None) -> dict[str, Any]:
    overrides: dict[str, Any] = {}
    for item in sets or []:
        if "=" not in item:
            fail(f"--set {item!r}: expected section.key=value (e.g. --set body.taper=0)")
        k, v = item.split("=", 1)
        overrides[k.strip()] = v.strip()
    return overrides


def _json_default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def print_metrics(metrics: dict[str, Any], title: str) -> None:
    from .analysis.metrics import METRIC_UNITS

    table = Table(title=title, show_header=True)
    table.add_column("metric")
    table.add_column("value", justify="right")
    table.add_column("unit")

    def cell(v: Any) -> str:
        return f"{v:.6g}" if isinstance(v, float) else str(v)

    for k, v in metrics.items():
        unit = METRIC_UNITS.get(k, "")
        if isinstance(v, dict):  # e.g. wave_speed_ratio_variants: one row per variant
            for sub, x in v.items():
                table.add_row(f"{k}.{sub}", cell(x), unit)
        else:
            table.add_row(k, cell(v), unit)
    out.print(table)


def check_writable(path: Path, option: str) -> None:
    """Fail (exit 2) now, before any work, if ``path`` could not be written later."""
    if path.is_dir():
        fail(f"{option} {str(path)!r}: is a directory")
    parent = path.absolute().parent
    while not parent.exists():  # the missing directories will be created: check the first one
        parent = parent.parent
    if not parent.is_dir():
        fail(f"{option} {str(path)!r}: {str(parent)!r} is not a directory")
    try:  # a real probe: permissions, read-only or special file systems (root ignores modes)
        with tempfile.NamedTemporaryFile(dir=parent, prefix=".anguilliform-probe-"):
            pass
    except OSError as exc:
        fail(f"{option} {str(path)!r}: cannot write in {str(parent)!r} ({exc.strerror})")
    if path.exists() and not os.access(path, os.W_OK):
        fail(f"{option} {str(path)!r}: the file is not writable")


def read_result(path: Path) -> Any:
    """open_result, with a missing, non-NetCDF or truncated file a one-line error (exit 2)."""
    from .simulate import open_result

    if not path.exists():
        fail(f"result file {str(path)!r} does not exist")
    if path.is_dir():
        fail(f"result file {str(path)!r} is a directory")
    try:
        return open_result(path)
    except (OSError, ValueError, KeyError) as exc:
        fail(f"cannot read {path}: {' '.join(str(exc).split())}")


def _version_callback(value: bool) -> None:
    if value:
        from ._version import __version__

        out.print(f"anguilliform {__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            callback=_version_callback,
            is_eager=True,
            metavar="",
            help="print the version and exit",
        ),
    ] = False,
) -> None:
    """Neuromechanical anguilliform swimmer."""


SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", "-s", help="override a key: section.key=value (repeatable)"),
]
#: Above this estimated size of a result file, ``run`` warns before starting.
LARGE_OUTPUT_BYTES = 200e6


ReadingOpt = Annotated[
    str | None,
    typer.Option(
        "--reading",
        help="a reading overlay (anguilliform presets lists them; fitted to the published ratios)",
    ),
]


def reading_overrides_for(preset: str, reading: str | None) -> dict[str, Any]:
    """The overrides of a reading overlay applied to a preset ({} without --reading)."""
    if reading is None:
        return {}
    from .experiments.readings import FITTED_LABEL, apply_reading, load_reading

    try:
        over = apply_reading(preset, load_reading(reading))
    except ConfigError as exc:
        fail(str(exc))
    err.print(f"reading {reading!r}: {FITTED_LABEL}, not the spec's defaults", highlight=False)
    return over


@app.command()
def run(
    name: Annotated[str, typer.Argument(help="preset name or TOML file")],
    set_: SetOpt = None,
    reading: ReadingOpt = None,
    t_end: Annotated[
        float | None,
        typer.Option(
            "--t-end",
            help='simulated time (s); under stop = "steady" the maximum (the run ends when the '
            "cycle-mean speed settles)",
        ),
    ] = None,
    n_links: Annotated[int | None, typer.Option("--n-links", help="number of links N")] = None,
    output: Annotated[
        Path | None,
        typer.Option(
            "-o", "--output", help="NetCDF file (default: NAME.nc; missing directories are created)"
        ),
    ] = None,
    as_json: Annotated[
        bool,
        typer.Option(
            "--json", metavar="", help='print the metrics as one JSON object (with "units")'
        ),
    ] = False,
    plot: Annotated[
        bool,
        typer.Option(
            "--plot/--no-plot",
            help="also write a snapshot PNG beside the NetCDF file (default: no)",
        ),
    ] = False,
    restart: Annotated[
        Path | None,
        typer.Option(
            "--restart",
            help="continue from the last state of this result file; --t-end is then the new end "
            "time (default: extend by the file's simulated duration)",
        ),
    ] = None,
) -> None:
    """Run a preset (or TOML file): writes the result to NAME.nc in the current directory (or the
    -o file), and with --plot a snapshot PNG beside it; prints each path written and the metrics.

    Under stop = "steady" (e.g. the control preset) --t-end is a maximum: the run stops when the
    cycle-mean speed settles, and warns if it did not. Ctrl-C (or SIGTERM) stops the run and
    writes the partial result (exit 130, or 143). Exit 1: the simulation failed (partial result
    written); 2: invalid input.
    """
    from .simulate import SimulationError, SimulationInterrupted, open_result, output_size, simulate

    overrides = {**reading_overrides_for(name, reading), **parse_sets(set_)}
    previous = None
    if restart is not None:
        if not restart.exists():
            fail(f"--restart {str(restart)!r}: file does not exist")
        try:
            previous = open_result(restart)
        except (OSError, ValueError) as exc:
            fail(f"--restart {restart}: cannot read it as a result file: {exc}")
        t_last = float(previous.dataset.time[-1])
        duration = t_last - float(previous.dataset.attrs.get("t_start_s", 0.0))
        overrides.setdefault("simulation.t_end", t_last + duration)
        if t_end is not None and t_end <= t_last:
            fail(f"--t-end = {t_end}: must exceed the restart file's last time {t_last:g} s")
    if t_end is not None:
        overrides["simulation.t_end"] = t_end
    if n_links is not None:
        overrides["simulation.n_links"] = n_links
    try:
        config = load_config(name, overrides)
    except ConfigError as exc:
        fail(str(exc))
    path = output or Path(f"{config.name}.nc")
    if restart is not None and path.resolve() == restart.resolve():
        fail(f"-o {path}: would overwrite the restart file; choose another output")
    check_writable(path, "--output")
    if plot:
        check_writable(path.with_suffix(".png"), "--plot")
    info = err.print if as_json else out.print  # stdout carries only the JSON with --json
    size = output_size(config)
    if size > LARGE_OUTPUT_BYTES:
        sim = config.simulation
        err.print(
            f"[yellow]warning:[/] the result will be {'up to ' if sim.stop == 'steady' else ''}"
            f"about {size / 1e6:.0f} MB ({sim.t_end:g} s every {sim.output_interval:g} s, "
            f"N = {sim.n_links}), held in memory and written to {path}; a larger "
            "--set simulation.output_interval=... makes it smaller",
            highlight=False,
            soft_wrap=True,
        )
    try:
        result = simulate(
            config, progress=not as_json and sys.stderr.isatty(), output=path, initial=previous
        )
    except SimulationInterrupted as exc:
        err.print(
            f"interrupted at t = {exc.time:.6g} s; partial result written to {path}",
            highlight=False,
            soft_wrap=True,
        )
        raise typer.Exit(128 + exc.signum) from None
    except ValueError as exc:  # the restart file does not fit this configuration
        if restart is None:
            raise
        fail(f"--restart {restart}: {exc}")
    except SimulationError as exc:
        if exc.partial is None:  # refused before integrating: nothing was written
            fail(str(exc))
        fail(f"{exc}; partial result written to {path}", code=1)
    info(f"wrote {path}", highlight=False, soft_wrap=True)
    metrics = result.metrics()
    if plot:
        from .viz.plotting import plot_snapshots

        plot_snapshots(result).savefig(path.with_suffix(".png"), dpi=120)
        info(f"wrote {path.with_suffix('.png')}", highlight=False, soft_wrap=True)
    if config.simulation.stop == "steady" and not metrics["steady_reached"]:
        sim = config.simulation
        err.print(
            f"[yellow]warning:[/] the swimming speed did not settle within t_end = {sim.t_end:g} s "
            f"(steady_tolerance {sim.steady_tolerance:g}): the metrics are transient; "
            "a longer --t-end lets the run reach the steady state",
            highlight=False,
            soft_wrap=True,
        )
    if as_json:
        from .analysis.metrics import METRIC_UNITS

        units = {k: METRIC_UNITS.get(k, "") for k in metrics}
        sys.stdout.write(json.dumps({**metrics, "units": units}, default=_json_default) + "\n")
    else:
        print_metrics(metrics, f"{config.name} -> {path}")


@app.command()
def presets() -> None:
    """List the shipped presets with a one-line description."""
    table = Table(show_header=True)
    table.add_column("preset")
    table.add_column("description")
    for k, v in list_presets().items():
        table.add_row(k, v)
    out.print(table)
    from .experiments.readings import FITTED_LABEL, list_readings

    readings = list_readings()
    if readings:
        rt = Table(show_header=True, title=f"readings (--reading NAME): {FITTED_LABEL}")
        rt.add_column("reading")
        rt.add_column("description")
        for k, v in readings.items():
            rt.add_row(k, v)
        out.print(rt)


@app.command("plot")
def plot_cmd(
    path: Annotated[Path, typer.Argument(help="result file (.nc)")],
    snapshots: Annotated[
        bool, typer.Option("--snapshots", help="centreline over the last cycle")
    ] = False,
    waves: Annotated[bool, typer.Option("--waves", help="activation and curvature waves")] = False,
    muscles: Annotated[bool, typer.Option("--muscles", help="muscle force and length")] = False,
    phase: Annotated[bool, typer.Option("--phase", help="phase lag against position")] = False,
    path_: Annotated[bool, typer.Option("--path", help="centre-of-mass path")] = False,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="PNG (one plot) or stem")
    ] = None,
) -> None:
    """Draw figures from a result file."""
    from .viz import plotting

    res = read_result(path)
    chosen = [k for k, v in (("snapshots", snapshots), ("waves", waves), ("muscles", muscles),
                             ("phase", phase), ("path", path_)) if v]  # fmt: skip
    chosen = chosen or ["snapshots"]
    makers = {
        "snapshots": plotting.plot_snapshots, "waves": plotting.plot_waves,
        "muscles": plotting.plot_muscles, "phase": plotting.plot_phase, "path": plotting.plot_path,
    }  # fmt: skip
    for kind in chosen:
        if output is not None and len(chosen) == 1:
            target = output
        else:
            stem = output.with_suffix("") if output else path.with_suffix("")
            target = Path(f"{stem}_{kind}.png")
        try:
            fig = makers[kind](res)
        except ValueError as exc:
            fail(f"--{kind}: {exc}")
        fig.savefig(target, dpi=120)
        out.print(f"wrote {target}")


def main() -> None:  # pragma: no cover
    app()


# ---- muscle-only protocols ------------------------------------------------------------------

muscle_app = typer.Typer(
    no_args_is_help=True, help="Muscle-only protocols, work loops and fitting."
)
app.add_typer(muscle_app, name="muscle")

ParamSet = Annotated[str, typer.Option("--parameter-set", help="Table M1 column: sine | isometric")]
OutOpt = Annotated[
    Path | None, typer.Option("-o", "--output", help="output file (.nc, or stem for --csv)")
]
CsvOpt = Annotated[bool, typer.Option("--csv", help="write CSV traces instead of NetCDF")]


def _muscle_params(name: str):
    from .model.muscle import muscle_parameters

    try:
        return muscle_parameters(name)
    except ValueError as exc:
        fail(str(exc))


def _save_protocol(ds, output: Path, csv: bool, fig) -> None:
    from .experiments.protocols import dataset_traces, write_traces

    output.parent.mkdir(parents=True, exist_ok=True)
    if csv:
        paths = write_traces(dataset_traces(ds), output.with_suffix(""))
        out.print("wrote " + ", ".join(map(str, paths)))
    else:
        from .simulate import cf_global_attributes

        title = f"anguilliform muscle {ds.attrs.get('protocol', 'protocol')}"
        ds.attrs.update(cf_global_attributes(title, f"muscle {ds.attrs.get('protocol', '')}"))
        ds.to_netcdf(output.with_suffix(".nc"), engine="h5netcdf")
        out.print(f"wrote {output.with_suffix('.nc')}")
    fig.savefig(output.with_suffix(".png"), dpi=120)
    out.print(f"wrote {output.with_suffix('.png')}")


def _check_range(name: str, value: float, lo: float, hi: float) -> None:
    if value != value:  # NaN fails every comparison: say what it is
        fail(f"{name} = nan: not a number (allowed: {lo} <= value <= {hi})")
    if not (lo <= value <= hi):
        fail(f"{name} = {value}: must be in [{lo}, {hi}]")


@muscle_app.command("isometric")
def muscle_isometric(
    lengths: Annotated[str, typer.Option(help="comma-separated lengths (mm)")] = "2.575,2.7,2.825",
    tetanus: Annotated[float, typer.Option(help="stimulus duration (s)")] = 0.36,
    duration: Annotated[float, typer.Option(help="protocol duration (s)")] = 1.0,
    parameter_set: ParamSet = "sine",
    output: OutOpt = None,
    csv: CsvOpt = False,
) -> None:
    """Isometric tetanus at several lengths (the source's Figure 5 left)."""
    from .experiments.protocols import isometric
    from .viz.plotting import plot_isometric

    try:
        ls = [float(x) for x in lengths.split(",")]
    except ValueError:
        fail(f"--lengths {lengths!r}: expected comma-separated numbers (mm)")
    for v in ls:
        _check_range("--lengths", v, 0.5, 10.0)
    _check_range("--tetanus", tetanus, 1e-3, 100.0)
    _check_range("--duration", duration, tetanus, 1000.0)
    ds = isometric(_muscle_params(parameter_set), ls, tetanus=tetanus, duration=duration)
    for i, L in enumerate(ls):
        s = ds.stress.isel(length=i).values
        k = int(np.argmax(s))
        lam = float(ds.force_length_factor.isel(length=i).values[k])
        out.print(
            f"L = {L:.3f} mm: peak P = {s[k] / 1e3:.2f} mN/mm² at t = {float(ds.time[k]):.3f} s, λ = {lam:.3f}"
        )
    _save_protocol(ds, output or Path("isometric.nc"), csv, plot_isometric(ds))


@muscle_app.command("sine")
def muscle_sine(
    phase: Annotated[list[float] | None, typer.Option(help="stimulus phase(s), repeatable")] = None,
    amplitude: Annotated[float, typer.Option(help="length amplitude (mm)")] = 0.125,
    frequency: Annotated[float, typer.Option(help="frequency (Hz)")] = 1.0,
    duty: Annotated[float, typer.Option(help="stimulus fraction of the cycle")] = 0.36,
    parameter_set: ParamSet = "sine",
    output: OutOpt = None,
    csv: CsvOpt = False,
) -> None:
    """Sinusoidal length change with a phased stimulus (Figure 5 right / Figure 7)."""
    from .experiments.protocols import sine
    from .viz.plotting import plot_sine

    phases = phase or [0.1]
    for p in phases:
        _check_range("--phase", p, 0.0, 1.0)
    _check_range("--amplitude", amplitude, 0.0, 1.0)
    _check_range("--frequency", frequency, 1e-3, 100.0)
    _check_range("--duty", duty, 1e-3, 0.999)
    ds = sine(
        _muscle_params(parameter_set),
        phases,
        amplitude_mm=amplitude,
        frequency=frequency,
        duty=duty,
    )
    for i, p in enumerate(phases):
        out.print(f"phase {p:.3f}: net work per cycle {float(ds.work[i]):.3f} J/m²")
    _save_protocol(ds, output or Path("sine.nc"), csv, plot_sine(ds))


@muscle_app.command("workloop")
def muscle_workloop(
    n_phases: Annotated[int, typer.Option(help="number of stimulus phases in [0, 1)")] = 20,
    loops: Annotated[
        str, typer.Option(help="phases whose force-length loops are drawn")
    ] = "0.2,0.7",
    amplitude: Annotated[float, typer.Option(help="length amplitude (mm)")] = 0.125,
    parameter_set: ParamSet = "sine",
    output: OutOpt = None,
) -> None:
    """Net work per cycle against stimulus phase, and force-length loops."""
    from .experiments.protocols import work_loop
    from .viz.plotting import plot_workloop

    _check_range("--n-phases", n_phases, 2, 1000)
    _check_range("--amplitude", amplitude, 0.0, 1.0)
    ds = work_loop(_muscle_params(parameter_set), n_phases, amplitude_mm=amplitude)
    best = int(np.argmax(ds.work.values))
    out.print(
        f"maximum net work {float(ds.work[best]):.3f} J/m² at phase {float(ds.phase[best]):.3f}"
    )
    fig = plot_workloop(ds, tuple(float(x) for x in loops.split(",")))
    _save_protocol(ds, output or Path("workloop.nc"), False, fig)


@muscle_app.command("fit")
def muscle_fit(
    traces: Annotated[
        list[Path], typer.Argument(help="CSV traces: time s, length mm, stimulus, force mN/mm²")
    ],
    params: Annotated[str, typer.Option(help="comma-separated parameters to fit")] = "k1,k2,k3,k4",
    start: Annotated[
        list[str] | None, typer.Option(help="start value name=value (SI), repeatable")
    ] = None,
    parameter_set: ParamSet = "sine",
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG of data vs fit")] = Path(
        "fit.png"
    ),
) -> None:
    """Fit muscle parameters to recorded force traces (scipy least_squares)."""
    from .experiments.protocols import fit_muscle, read_traces, simulate_trace
    from .viz.plotting import plot_fit

    for p in traces:
        if not p.exists():
            fail(f"trace file {str(p)!r} does not exist")
    try:
        data = read_traces(traces)
    except ValueError as exc:
        fail(str(exc))
    st: dict[str, float] = {}
    for item in start or []:
        k, _, v = item.partition("=")
        try:
            st[k] = float(v)
        except ValueError:
            fail(f"--start {item!r}: expected name=value")
    try:
        res = fit_muscle(data, params.split(","), base=_muscle_params(parameter_set), start=st)
    except ValueError as exc:
        fail(str(exc))
    table = Table(title=f"fit ({res.message})")
    for col in ("parameter", "value (SI)", "std. error"):
        table.add_column(col)
    for n, v, e in zip(res.names, res.values, res.stderr, strict=True):
        table.add_row(n, f"{v:.6g}", f"{e:.3g}")
    out.print(table)
    out.print(f"residual norm {res.residual_norm / 1e3:.4g} mN/mm², {res.nfev} evaluations")
    plot_fit(data, [simulate_trace(res.params, tr) for tr in data]).savefig(output, dpi=120)
    out.print(f"wrote {output}")


@app.command("calibrate")
def calibrate_cmd(
    target: Annotated[float, typer.Option(help="control wave-speed ratio to reach")] = 0.78,
    lo: Annotated[float, typer.Option(help="lower end of the c_zeta bracket")] = 5.0,
    hi: Annotated[float, typer.Option(help="upper end of the c_zeta bracket")] = 60.0,
) -> None:
    """Find the curvature gain c_zeta that gives the control ratio (spec §7), by root finding."""
    from .config import load_config
    from .experiments.calibrate import calibrate

    _check_range("--target", target, 0.01, 10.0)
    if not 0 < lo < hi:
        fail(f"--lo = {lo}, --hi = {hi}: need 0 < lo < hi")
    try:
        res = calibrate(target=target, bracket=(lo, hi))
    except ValueError as exc:
        fail(str(exc))
    m = res.metrics
    shipped = load_config("control").muscle.curvature_gain
    out.print(f"c_zeta = {res.curvature_gain:.6g}  (shipped default: {shipped:.6g})")
    out.print(
        f"control: ratio {m['wave_speed_ratio']:.4f}, swim speed {m['swim_speed']:.4f} BL/s "
        f"(published 0.40), slip {m['slip']:.4f} (published 0.51), {len(res.evaluations)} runs"
    )
    out.print(
        f"To use it: anguilliform run control --set muscle.curvature_gain={res.curvature_gain:.6g}",
        markup=False,
        highlight=False,
    )
    out.print(
        f"To ship it, set `curvature_gain = {res.curvature_gain:.6g}` in the [muscle] section of "
        "src/anguilliform/presets/control.toml (every experiment preset extends control).",
        markup=False,
        highlight=False,
    )


def _plain(message: str) -> str:
    """``message`` printed as is: ``[fixed]``, ``[parameters]`` are not rich markup."""
    from rich.markup import escape as _escape

    return _escape(message)


def _process_start() -> float:
    """``time.perf_counter()`` at this process's start (interpreter start-up and imports included)."""
    import time

    try:
        import psutil  # a dependency of distributed

        return time.perf_counter() - max(0.0, time.time() - psutil.Process().create_time())
    except Exception:  # no psutil, or no process table: count from now
        return time.perf_counter()


@app.command("reproduce")
def reproduce_cmd(
    output: Annotated[Path, typer.Option("-o", "--output", help="output directory")] = Path(
        "reproduction"
    ),
    jobs: Annotated[
        int | None, typer.Option("--jobs", "-j", help="parallel processes (default: cores)")
    ] = None,
    quick: Annotated[bool, typer.Option("--quick", help="smoke mode: short runs, N = 21")] = False,
    only: Annotated[str | None, typer.Option("--only", help="comma-separated run names")] = None,
    reading: ReadingOpt = None,
) -> None:
    """Rerun every experiment of the source and write report.md, report.html, metrics.json.

    Ctrl-C (exit 130) or SIGTERM (exit 143) stops the runs in flight; finished runs are kept and a
    rerun of the same command reuses them.
    """
    import time

    from .experiments._workers import Interrupted, interrupts
    from .experiments.reproduce import reproduce

    started = _process_start()
    if reading is not None:
        reading_overrides_for("control", reading)  # validates the name
    if jobs is not None and not 1 <= jobs <= 1024:
        fail(f"--jobs = {jobs}: must be in [1, 1024]")
    with interrupts():
        try:
            res = reproduce(output, jobs=jobs, quick=quick, only=only.split(",") if only else None,
                            progress=sys.stderr.isatty(), started=started,
                            **({"reading": reading} if reading else {}))  # fmt: skip
        except ValueError as exc:
            fail(_plain(str(exc)))
        except Interrupted as exc:
            if exc.total == 0:
                fail(f"interrupted ({exc.signal_name}) before any run started", exc.exit_code)
            where = "while writing the report" if exc.done == exc.total else ""
            fail(_plain(f"interrupted ({exc.signal_name}){' ' + where if where else ''}: "
                        f"{exc.done} of {exc.total} runs done, kept in {output / 'runs'}; rerun the "
                        "same command to resume"), exc.exit_code)  # fmt: skip
    st = res["status"]
    failed = [k for k, v in st.items() if v.startswith("failed")]
    out.print(f"{len(st)} runs: {sum(v == 'computed' for v in st.values())} computed, "
              f"{sum(v == 'reused' for v in st.values())} reused, {len(failed)} failed "
              f"in {time.perf_counter() - started:.0f} s")  # fmt: skip
    out.print(f"wrote {output / 'report.md'}, {output / 'report.html'}, {output / 'metrics.json'}")
    if failed:
        raise typer.Exit(1)


@app.command("animate")
def animate_cmd(
    path: Annotated[Path, typer.Argument(help="result file (.nc)")],
    output: Annotated[
        Path, typer.Option("-o", "--output", help=".gif (or .mp4 with an ffmpeg writer)")
    ] = Path("swim.gif"),
    fps: Annotated[int, typer.Option(help="frames per second")] = 20,
    every: Annotated[int, typer.Option(help="use every k-th output sample")] = 5,
) -> None:
    """Animate a run: the body in the lab frame, muscles coloured, centre-of-mass trail."""
    from .viz.plotting import animate

    _check_range("--fps", fps, 1, 120)
    _check_range("--every", every, 1, 10_000)
    if output.suffix not in (".gif", ".mp4"):
        fail(f"--output {str(output)!r}: must end in .gif or .mp4")
    if output.suffix == ".mp4" and not _mp4_writer():
        fail(
            f"--output {str(output)!r}: writing MP4 needs ffmpeg (pip install imageio-ffmpeg, "
            "or av); write a .gif instead"
        )
    check_writable(output, "--output")
    res = read_result(path)
    n = animate(res, output, fps=fps, every=every)
    out.print(f"wrote {output} ({n} frames)")


def _mp4_writer() -> bool:
    """True if imageio can write MP4: the pyav plugin, or imageio-ffmpeg with its ffmpeg binary."""
    import importlib.util

    if importlib.util.find_spec("av") is not None:
        return True
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # not installed, or no binary found
        return False
    return True


def _warnings_to_stderr(logger: str) -> None:
    """Show the library's warnings (e.g. a skipped journal line) as ``warning: ...`` on stderr."""
    import logging

    class _Handler(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            err.print(
                f"[yellow]warning:[/] {_plain(record.getMessage())}",
                highlight=False,
                soft_wrap=True,
            )

    lg = logging.getLogger(logger)
    if not any(isinstance(h, _Handler) for h in lg.handlers):
        lg.addHandler(_Handler(logging.WARNING))
        lg.propagate = False


LocalJobsOpt = Annotated[
    int | None, typer.Option("--jobs", "-j", help="local processes (default: cores)")
]
SchedulerOpt = Annotated[
    str | None, typer.Option("--scheduler", help="Dask scheduler, tcp://host:port")
]


@app.command("sweep")
def sweep_cmd(
    spec: Annotated[str, typer.Argument(help="sweep TOML file, or a shipped sweep name")],
    output: Annotated[Path, typer.Option("-o", "--output", help="output directory")] = Path(
        "sweep"
    ),
    jobs: LocalJobsOpt = None,
    scheduler: SchedulerOpt = None,
    keep_runs: Annotated[
        bool, typer.Option("--keep-runs", help="keep every run's NetCDF file")
    ] = False,
    overwrite: Annotated[
        bool,
        typer.Option(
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
    import dataclasses

    from .experiments._workers import Interrupted, interrupts
    from .experiments.sweep import load_sweep, run_sweep

    if jobs is not None and not 1 <= jobs <= 1024:
        fail(f"--jobs = {jobs}: must be in [1, 1024]")
    _warnings_to_stderr("anguilliform.experiments.sweep")
    with interrupts():
        try:
            sp = load_sweep(spec)
            if reading is not None:  # the reading under the sweep's own fixed keys and points
                sp = dataclasses.replace(
                    sp, fixed={**reading_overrides_for(sp.base, reading), **sp.fixed}
                )
            c = run_sweep(sp, output, jobs=jobs, scheduler=scheduler, keep_runs=keep_runs,
                          progress=sys.stderr.isatty(), overwrite=overwrite)  # fmt: skip
        except ConfigError as exc:
            fail(_plain(str(exc)))
        except Interrupted as exc:
            if exc.total == 0:  # before the points were counted, or while writing the table
                fail(f"interrupted ({exc.signal_name}); every finished point is kept in "
                     f"{output / 'journal.jsonl'}: rerun the same command to resume",
                     exc.exit_code)  # fmt: skip
            fail(_plain(f"interrupted ({exc.signal_name}): {exc.done} of {exc.total} points done, "
                        f"kept in {output / 'journal.jsonl'} and {output / 'results.nc'}; rerun the "
                        "same command to resume"), exc.exit_code)  # fmt: skip
    out.print(f"{c['total']} points: {c['computed']} computed now, {c['ok']} ok, {c['failed']} failed "
              f"-> {output / 'results.nc'}")  # fmt: skip


@app.command("sweep-report")
def sweep_report_cmd(
    directory: Annotated[Path, typer.Argument(help="sweep output directory")],
    metrics: Annotated[
        str | None,
        typer.Option(
            help="comma-separated metric names [default: wave_speed_ratio,swim_speed,slip,work_net]"
        ),
    ] = None,
) -> None:
    """Response plots, heat maps and Sobol' indices of a finished sweep."""
    from .experiments.sweep import sweep_report

    if not (directory / "results.nc").exists():
        fail(_plain(f"{directory}: no results.nc (run `anguilliform sweep` first)"))
    names = None if metrics is None else [m.strip() for m in metrics.split(",") if m.strip()]
    try:
        path = sweep_report(directory, names)
    except ConfigError as exc:
        fail(_plain(str(exc)))
    out.print(f"wrote {path}")


@app.command("readings-search")
def readings_search_cmd(
    output: Annotated[Path, typer.Option("-o", "--output", help="output directory")] = Path(
        "readings"
    ),
    quick: Annotated[
        bool, typer.Option("--quick", help="the §10 readings alone and 4 space-filling points")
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
    from .experiments.readings import readings_search, search_report

    if jobs is not None and not 1 <= jobs <= 1024:
        fail(f"--jobs = {jobs}: must be in [1, 1024]")
    c = readings_search(output, quick=quick, jobs=jobs, scheduler=scheduler, limit=limit,
                        progress=sys.stderr.isatty())  # fmt: skip
    if ship is not None:
        search_report(output, quick=quick, overlay_dir=ship)
    out.print(f"{c['total']} readings: {c['computed']} computed now, {c['ok']} ok, "
              f"{c['failed']} failed -> {output / 'readings.md'}")  # fmt: skip
