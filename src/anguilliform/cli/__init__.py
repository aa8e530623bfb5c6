"""Command-line interface: a thin layer over the library (style.md §11).

Exit status: 0 success, 1 simulation failure (partial results are written), 2 invalid input (or an
output that cannot be written), 3 some runs of sweep, reproduce, readings-search, what-would-it-take or fluid-study failed
(everything else written), 130 (SIGINT) or 143 (SIGTERM): interrupted (partial results written).

The commands live in ``run`` (run, presets), ``config`` (the ``config`` group: show), ``figures`` (plot, animate), ``experiments``
(calibrate, reproduce, sweep, sweep-report, readings-search, what-would-it-take), ``fluid_study`` (fluid-study) and ``muscle`` (the ``muscle``
group), ``kinematics`` (the ``kinematics`` group: export, analyse, compare), ``explore``, ``warmup``; ``_common`` holds what they share. They are registered here, in the order --help lists
them.
"""

from __future__ import annotations

from typing import Annotated

import typer

from ._common import (
    Command,
    Group,
    LocalJobsOpt,
    ReadingOpt,
    SchedulerOpt,
    SetOpt,
    check_writable,
    err,
    fail,
    out,
    parse_sets,
    print_metrics,
    read_result,
    reading_overrides_for,
)
from .config import config_app, config_show
from .experiments import (
    calibrate_cmd,
    readings_search_cmd,
    reproduce_cmd,
    sweep_cmd,
    sweep_report_cmd,
    what_would_it_take_cmd,
)
from .explore import explore_cmd
from .figures import animate_cmd, plot_cmd
from .fluid_study import fluid_study_cmd
from .kinematics import kinematics_app
from .muscle import muscle_app, muscle_fit, muscle_isometric, muscle_sine, muscle_workloop
from .run import LARGE_OUTPUT_BYTES, presets, run
from .warmup import warmup

__all__ = [
    "LARGE_OUTPUT_BYTES",
    "LocalJobsOpt",
    "ReadingOpt",
    "SchedulerOpt",
    "SetOpt",
    "animate_cmd",
    "app",
    "calibrate_cmd",
    "check_writable",
    "config_app",
    "config_show",
    "err",
    "explore_cmd",
    "fail",
    "fluid_study_cmd",
    "kinematics_app",
    "muscle_app",
    "muscle_fit",
    "muscle_isometric",
    "muscle_sine",
    "muscle_workloop",
    "out",
    "parse_sets",
    "plot_cmd",
    "presets",
    "print_metrics",
    "read_result",
    "reading_overrides_for",
    "readings_search_cmd",
    "reproduce_cmd",
    "run",
    "sweep_cmd",
    "sweep_report_cmd",
    "warmup",
    "what_would_it_take_cmd",
]

app = typer.Typer(cls=Group, add_completion=False, no_args_is_help=True)


def _version_callback(value: bool) -> None:
    if value:
        from .._version import __version__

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
    from ..numerics.kernel_cache import drop_stale_kernels

    drop_stale_kernels()  # before any command compiles a kernel (the muscle protocols, a run)


app.command("run", cls=Command)(run)
app.command("presets", cls=Command)(presets)
app.add_typer(config_app, name="config")
app.command("plot", cls=Command)(plot_cmd)
app.add_typer(muscle_app, name="muscle")
app.command("calibrate", cls=Command)(calibrate_cmd)
app.command("reproduce", cls=Command)(reproduce_cmd)
app.command("animate", cls=Command)(animate_cmd)
app.add_typer(kinematics_app, name="kinematics")
app.command("sweep", cls=Command)(sweep_cmd)
app.command("sweep-report", cls=Command)(sweep_report_cmd)
app.command("readings-search", cls=Command)(readings_search_cmd)
app.command("what-would-it-take", cls=Command)(what_would_it_take_cmd)
app.command("fluid-study", cls=Command)(fluid_study_cmd)
app.command("explore", cls=Command)(explore_cmd)
app.command("warmup", cls=Command)(warmup)
