"""``anguilliform muscle ...``: the muscle-only protocols (isometric tetanus, sinusoidal length
change, work loop) and the fit of muscle parameters to recorded force traces."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table

from ._common import Command, Group, fail, flag, floats_in, out, parse_floats, ranged

if TYPE_CHECKING:
    from ..model.muscle import MuscleParameters

muscle_app = typer.Typer(
    cls=Group, no_args_is_help=True, help="Muscle-only protocols, work loops and fitting."
)

ParamSet = Annotated[str, typer.Option("--parameter-set", help="Table M1 column: sine | isometric")]
OutOpt = Annotated[
    Path | None, typer.Option("-o", "--output", help="output file (.nc, or stem for --csv)")
]
CsvOpt = Annotated[bool, flag("--csv", help="write CSV traces instead of NetCDF")]
AmplitudeOpt = Annotated[float, ranged("--amplitude", lo=0.0, hi=1.0, help="length amplitude (mm)")]


def _muscle_params(name: str) -> MuscleParameters:
    """Table M1's parameter set ``name`` (SI), an unknown name a one-line error (exit 2)."""
    from ..model.muscle import muscle_parameters

    try:
        return muscle_parameters(name)
    except ValueError as exc:
        fail(str(exc))


def _save_protocol(ds: Any, output: Path, csv: bool, fig: Any) -> None:
    """The protocol's traces (CF NetCDF, or CSV with --csv) and its figure (PNG) at ``output``."""
    from ..experiments.protocols import dataset_traces, write_traces

    output.parent.mkdir(parents=True, exist_ok=True)
    if csv:
        paths = write_traces(dataset_traces(ds), output.with_suffix(""))
        out.print("wrote " + ", ".join(map(str, paths)))
    else:
        from ..driver import cf_global_attributes

        title = f"anguilliform muscle {ds.attrs.get('protocol', 'protocol')}"
        ds.attrs.update(cf_global_attributes(title, f"muscle {ds.attrs.get('protocol', '')}"))
        ds.to_netcdf(output.with_suffix(".nc"), engine="h5netcdf")
        out.print(f"wrote {output.with_suffix('.nc')}")
    fig.savefig(output.with_suffix(".png"), dpi=120)
    out.print(f"wrote {output.with_suffix('.png')}")


@muscle_app.command("isometric", cls=Command)
def muscle_isometric(
    lengths: Annotated[
        str,
        typer.Option(
            callback=floats_in(0.5, 10.0, "mm"),
            help="comma-separated lengths (mm), each in [0.5, 10]",
        ),
    ] = "2.575,2.7,2.825",
    tetanus: Annotated[
        float, ranged("--tetanus", lo=1e-3, hi=100.0, help="stimulus duration (s)")
    ] = 0.36,
    duration: Annotated[
        float,
        ranged("--duration", lo=1e-3, hi=1000.0, help="protocol duration (s), at least --tetanus"),
    ] = 1.0,
    parameter_set: ParamSet = "sine",
    output: OutOpt = None,
    csv: CsvOpt = False,
) -> None:
    """Isometric tetanus at several lengths (the source's Figure 5 left)."""
    import numpy as np

    from ..experiments.protocols import isometric
    from ..viz.plotting import plot_isometric

    if duration < tetanus:  # a range that depends on another option: checked here, same message
        raise typer.BadParameter(
            f"{duration} is not in the range --tetanus ({tetanus}) <= value <= 1000.0",
            param_hint="'--duration'",
        )
    ls = parse_floats(lengths)
    ds = isometric(_muscle_params(parameter_set), ls, tetanus=tetanus, duration=duration)
    for i, L in enumerate(ls):
        s = ds.stress.isel(length=i).values
        k = int(np.argmax(s))
        lam = float(ds.force_length_factor.isel(length=i).values[k])
        out.print(
            f"L = {L:.3f} mm: peak P = {s[k] / 1e3:.2f} mN/mm² at t = {float(ds.time[k]):.3f} s, λ = {lam:.3f}"
        )
    _save_protocol(ds, output or Path("isometric.nc"), csv, plot_isometric(ds))


@muscle_app.command("sine", cls=Command)
def muscle_sine(
    phase: Annotated[
        list[float] | None,
        ranged("--phase", lo=0.0, hi=1.0, help="stimulus phase(s), repeatable"),
    ] = None,
    amplitude: AmplitudeOpt = 0.125,
    frequency: Annotated[
        float, ranged("--frequency", lo=1e-3, hi=100.0, help="frequency (Hz)")
    ] = 1.0,
    duty: Annotated[
        float, ranged("--duty", lo=1e-3, hi=0.999, help="stimulus fraction of the cycle")
    ] = 0.36,
    parameter_set: ParamSet = "sine",
    output: OutOpt = None,
    csv: CsvOpt = False,
) -> None:
    """Sinusoidal length change with a phased stimulus (Figure 5 right / Figure 7)."""
    from ..experiments.protocols import sine
    from ..viz.plotting import plot_sine

    phases = phase or [0.1]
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


@muscle_app.command("workloop", cls=Command)
def muscle_workloop(
    n_phases: Annotated[
        int,
        ranged("--n-phases", lo=2, hi=1000, kind=int, help="number of stimulus phases in [0, 1)"),
    ] = 20,
    loops: Annotated[
        str,
        typer.Option(
            callback=floats_in(0.0, 1.0),
            help="phases whose force-length loops are drawn, each in [0, 1]",
        ),
    ] = "0.2,0.7",
    amplitude: AmplitudeOpt = 0.125,
    parameter_set: ParamSet = "sine",
    output: OutOpt = None,
) -> None:
    """Net work per cycle against stimulus phase, and force-length loops."""
    import numpy as np

    from ..experiments.protocols import work_loop
    from ..viz.plotting import plot_workloop

    ds = work_loop(_muscle_params(parameter_set), n_phases, amplitude_mm=amplitude)
    best = int(np.argmax(ds.work.values))
    out.print(
        f"maximum net work {float(ds.work[best]):.3f} J/m² at phase {float(ds.phase[best]):.3f}"
    )
    fig = plot_workloop(ds, tuple(parse_floats(loops)))
    _save_protocol(ds, output or Path("workloop.nc"), False, fig)


def _start_values(start: list[str] | None) -> dict[str, float]:
    """``--start name=value`` items (SI) as a dict."""
    st: dict[str, float] = {}
    for item in start or []:
        k, _, v = item.partition("=")
        try:
            st[k] = float(v)
        except ValueError:
            fail(f"--start {item!r}: expected name=value")
    return st


@muscle_app.command("fit", cls=Command)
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
    from ..experiments.protocols import fit_muscle, read_traces, simulate_trace
    from ..viz.plotting import plot_fit

    for p in traces:
        if not p.exists():
            fail(f"trace file {str(p)!r} does not exist")
    try:
        data = read_traces(traces)
    except ValueError as exc:
        fail(str(exc))
    st = _start_values(start)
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
