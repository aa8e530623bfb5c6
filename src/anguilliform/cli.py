"""Command-line interface: a thin layer over the library (style.md §11).

Exit status: 0 success, 1 simulation failure (partial results are written), 2 invalid input.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from .config import ConfigError, list_presets, load_config

app = typer.Typer(
    add_completion=False, no_args_is_help=True, help="Neuromechanical anguilliform swimmer."
)
err = Console(stderr=True)
out = Console()


def fail(message: str, code: int = 2) -> None:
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
    table = Table(title=title, show_header=True)
    table.add_column("metric")
    table.add_column("value", justify="right")
    for k, v in metrics.items():
        table.add_row(k, f"{v:.6g}" if isinstance(v, float) else str(v))
    out.print(table)


SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", "-s", help="override a key: section.key=value (repeatable)"),
]


@app.command()
def run(
    name: Annotated[str, typer.Argument(help="preset name or TOML file")],
    set_: SetOpt = None,
    t_end: Annotated[float | None, typer.Option("--t-end", help="simulated time (s)")] = None,
    n_links: Annotated[int | None, typer.Option("--n-links", help="number of links N")] = None,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="NetCDF file (default NAME.nc)")
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="print the metrics as one JSON object")
    ] = False,
    plot: Annotated[
        bool, typer.Option(help="also write a snapshot PNG beside the NetCDF file")
    ] = True,
) -> None:
    """Run a preset (or TOML file) and write a NetCDF result and a snapshot PNG."""
    from .simulate import SimulationError, simulate

    overrides = parse_sets(set_)
    if t_end is not None:
        overrides["simulation.t_end"] = t_end
    if n_links is not None:
        overrides["simulation.n_links"] = n_links
    try:
        config = load_config(name, overrides)
    except ConfigError as exc:
        fail(str(exc))
    path = output or Path(f"{config.name}.nc")
    try:
        result = simulate(config, progress=not as_json and sys.stderr.isatty(), output=path)
    except SimulationError as exc:
        fail(f"{exc}\npartial result written to {path}", code=1)
    metrics = result.metrics()
    if plot:
        from .plotting import plot_snapshots

        plot_snapshots(result).savefig(path.with_suffix(".png"), dpi=120)
    if as_json:
        sys.stdout.write(json.dumps(metrics, default=_json_default) + "\n")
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
    from . import plotting
    from .simulate import open_result

    if not path.exists():
        fail(f"result file {str(path)!r} does not exist")
    try:
        res = open_result(path)
    except (OSError, ValueError) as exc:
        fail(f"cannot read {path}: {exc}")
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
