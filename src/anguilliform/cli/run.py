"""``anguilliform run`` (one preset or TOML file, optionally restarted from a result file) and
``anguilliform presets``."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table

from ._common import (
    ReadingOpt,
    SetOpt,
    check_writable,
    err,
    fail,
    flag,
    out,
    parse_sets,
    print_metrics,
    reading_overrides_for,
)

if TYPE_CHECKING:
    from ..config import Config

#: Above this estimated size of a result file (bytes), ``run`` warns before starting.
LARGE_OUTPUT_BYTES = 200e6


def _json_default(o: Any) -> Any:
    """numpy scalars and arrays as plain JSON numbers and lists."""
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def _restart_from(restart: Path, t_end: float | None, overrides: dict[str, Any]) -> Any:
    """The result to continue from; without --t-end the run extends it by its own duration."""
    from ..driver import open_result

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
    return previous


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A nested configuration dict as {dotted key: value}."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _warn_if_changed(config: Config, previous: Any) -> None:
    """One warning line naming each key (but the end time) whose value differs from the
    restart file's configuration: the continuation runs with the new values, which may be
    intended (a change mid-run) or a forgotten --set of the first run."""
    old, new = _flat(previous.config.to_dict()), _flat(config.to_dict())
    keys = sorted(k for k in old.keys() | new.keys()
                  if k != "simulation.t_end" and old.get(k) != new.get(k))  # fmt: skip
    if not keys:
        return
    shown = ", ".join(f"{k} (file {old.get(k)!r}, now {new.get(k)!r})" for k in keys[:6])
    more = f" and {len(keys) - 6} more" if len(keys) > 6 else ""
    err.print(
        f"[yellow]warning:[/] the configuration differs from the restart file's in {shown}{more}:"
        " the continuation runs with the new values",
        highlight=False,
        soft_wrap=True,
    )


def _configure(
    name: str,
    overrides: dict[str, Any],
    restart: Path | None,
    t_end: float | None,
    n_links: int | None,
) -> tuple[Config, Any]:
    """The validated configuration (reading, --set, --t-end, --n-links) and the restart result."""
    from ..config import ConfigError, load_config

    previous = None if restart is None else _restart_from(restart, t_end, overrides)
    if t_end is not None:
        overrides["simulation.t_end"] = t_end
    if n_links is not None:
        overrides["simulation.n_links"] = n_links
    try:
        config = load_config(name, overrides)
    except ConfigError as exc:
        fail(str(exc))
    if previous is not None:
        _warn_if_changed(config, previous)
    return config, previous


def _check_outputs(
    config: Config, output: Path | None, restart: Path | None, plot: bool, overwrite: bool
) -> Path:
    """The result path, every file to be written checked writable now (exit 2 before the run).

    The default NAME.nc is not replaced without ``--overwrite``; ``-o`` names the file to write."""
    path = output or Path(f"{config.name}.nc")
    if restart is not None and path.resolve() == restart.resolve():
        fail(f"-o {path}: would overwrite the restart file; choose another output")
    if output is None and not overwrite and path.exists():
        fail(
            f"{str(path)!r} exists (an earlier run's result): pass --overwrite to replace it, "
            "or -o to choose another file"
        )
    check_writable(path, "--output")
    if plot:
        check_writable(path.with_suffix(".png"), "--plot")
    return path


def _warn_if_large(config: Config, path: Path) -> None:
    """Warn before a run whose samples (held in memory, then written) exceed LARGE_OUTPUT_BYTES."""
    from ..driver import output_size

    size = output_size(config)
    if size <= LARGE_OUTPUT_BYTES:
        return
    sim = config.simulation
    err.print(
        f"[yellow]warning:[/] the result will be {'up to ' if sim.stop == 'steady' else ''}"
        f"about {size / 1e6:.0f} MB ({sim.t_end:g} s every {sim.output_interval:g} s, "
        f"N = {sim.n_links}), held in memory and written to {path}; a larger "
        "--set simulation.output_interval=... makes it smaller",
        highlight=False,
        soft_wrap=True,
    )


def _integrate(
    config: Config, path: Path, previous: Any, restart: Path | None, progress: bool
) -> Any:
    """simulate(), its failures as exit codes: 1 failed (partial written), 2 refused, 128+signal."""
    from ..driver import SimulationError, SimulationInterrupted, simulate

    try:
        return simulate(config, progress=progress, output=path, initial=previous)
    except SimulationInterrupted as exc:
        err.print(
            f"interrupted at t = {exc.time:.6g} s; partial result written to {path}",
            highlight=False,
            soft_wrap=True,
        )
        raise typer.Exit(128 + exc.signum) from None
    except (
        ValueError
    ) as exc:  # refused before any work: a flow grid, or a restart that does not fit
        fail(str(exc) if restart is None else f"--restart {restart}: {exc}")
    except ImportError as exc:  # the cfd extra, or fluid.target = 'gpu' without cupy or a device
        from ..model.flow import CFD_MISSING, GPU_MISSING

        if str(exc) != CFD_MISSING and not str(exc).startswith(GPU_MISSING.split("{")[0]):
            raise
        fail(str(exc))
    except SimulationError as exc:
        if exc.partial is None:  # refused before integrating: nothing was written
            fail(str(exc))
        fail(f"{exc}; partial result written to {path}", code=1)


def _warn_if_unsteady(metrics: dict[str, Any], config: Config) -> None:
    """One warning, under either stop rule, when the run did not swim steadily (metrics['steady'])."""
    if metrics.get("steady", True):
        return
    sim = config.simulation
    drift = metrics.get("speed_drift_per_cycle")
    measured = (
        []
        if drift is None
        else [f"the cycle-mean swimming speed changed by {100 * drift:.3g} % over the last cycle"]
    )
    if "steady" in metrics.get("notes", {}):  # fewer than three complete cycles
        measured.append(metrics["notes"]["steady"])
    how = "the swimming speed did not settle within" if sim.stop == "steady" else "the run ended at"
    err.print(
        f"[yellow]warning:[/] not steady: {how} t_end = {sim.t_end:g} s; {'; '.join(measured)} "
        f"(steady_tolerance {100 * sim.steady_tolerance:g} %): the metrics are transient; a longer "
        "--t-end (or --set simulation.stop=steady) lets the run reach the steady state",
        highlight=False,
        soft_wrap=True,
    )


def _report(
    result: Any, config: Config, path: Path, plot: bool, as_json: bool, info: Callable[..., None]
) -> None:
    """The snapshot PNG (--plot), the not-steady warning, and the metrics (table or JSON); a run
    too short for them (a restart of less than one cycle) gets a one-line warning instead."""
    try:
        metrics = result.metrics()
    except ValueError as exc:
        extra = " and no snapshot PNG (it shows the last cycle)" if plot else ""
        err.print(f"[yellow]warning:[/] no metrics{extra}: {exc}", highlight=False, soft_wrap=True)
        return
    if plot:
        from ..viz.plotting import plot_snapshots

        plot_snapshots(result).savefig(path.with_suffix(".png"), dpi=120)
        info(f"wrote {path.with_suffix('.png')}", highlight=False, soft_wrap=True)
    _warn_if_unsteady(metrics, config)
    if as_json:
        from .._version import provenance
        from ..analysis.metrics import METRIC_UNITS

        units = {k: METRIC_UNITS.get(k, "") for k in metrics}
        doc = {**provenance(config), **metrics, "units": units}
        sys.stdout.write(json.dumps(doc, default=_json_default) + "\n")
    else:
        print_metrics(metrics, f"{config.name} -> {path}")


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
        bool, flag("--json", help='print the metrics as one JSON object (with "units")')
    ] = False,
    plot: Annotated[
        bool,
        flag(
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
    overwrite: Annotated[
        bool, flag("--overwrite", help="replace an existing NAME.nc (the default output)")
    ] = False,
) -> None:
    """Run a preset (or TOML file): writes the result to NAME.nc in the current directory (or the
    -o file), and with --plot a snapshot PNG beside it; prints each path written and the metrics.

    Under stop = "steady" (e.g. the control preset) --t-end is a maximum: the run stops when the
    cycle-mean speed settles, and warns if it did not. Ctrl-C (or SIGTERM) stops the run and
    writes the partial result (exit 130, or 143). Exit 1: the simulation failed (partial result
    written); 2: invalid input, or NAME.nc exists and no --overwrite (-o replaces its file).
    """
    overrides = {**reading_overrides_for(name, reading), **parse_sets(set_)}
    config, previous = _configure(name, overrides, restart, t_end, n_links)
    path = _check_outputs(config, output, restart, plot, overwrite)
    info = err.print if as_json else out.print  # stdout carries only the JSON with --json
    _warn_if_large(config, path)
    progress = not as_json and sys.stderr.isatty()
    result = _integrate(config, path, previous, restart, progress)
    info(f"wrote {path}", highlight=False, soft_wrap=True)
    _report(result, config, path, plot, as_json, info)


def presets() -> None:
    """List the shipped presets with a one-line description."""
    from ..config import list_presets

    table = Table(show_header=True)
    table.add_column("preset")
    table.add_column("description")
    for k, v in list_presets().items():
        table.add_row(k, v)
    out.print(table)
    from ..experiments.readings import FITTED_LABEL, list_readings

    readings = list_readings()
    if readings:
        rt = Table(show_header=True, title=f"readings (--reading NAME): {FITTED_LABEL}")
        rt.add_column("reading")
        rt.add_column("description")
        for k, v in readings.items():
            rt.add_row(k, v)
        out.print(rt)
