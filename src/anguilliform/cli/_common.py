"""What every command shares: the consoles, the one-line error exit, the option declarations
(flags, ranged numbers, --set, --reading, --jobs) and the result-file and output-path checks."""

from __future__ import annotations

import logging
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table
from typer.core import TyperCommand, TyperGroup

err = Console(stderr=True)
out = Console()


def fail(message: str, code: int = 2) -> NoReturn:
    """Print a clear message on stderr (no traceback) and exit; the message is printed as is
    (its brackets, e.g. a list of values, are not rich markup)."""
    err.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def fail_write(exc: OSError, path: Path | str | None = None) -> NoReturn:
    """An output that could not be written: one line naming the path and the OS's reason, exit 2."""
    where = exc.filename if exc.filename is not None else path
    reason = exc.strerror or str(exc) or type(exc).__name__
    fail(f"cannot write {str(where)!r}: {reason}")


#: Exit status of a command that ran many simulations and finished, with some of them failed.
SOME_FAILED = 3


def some_failed(failed: int, total: int, what: str, where: str) -> None:
    """After everything is written: with any failure, one line on stderr and exit 3."""
    if failed:
        err.print(
            f"[bold red]error:[/] {failed} of {total} {what} failed (see {plain(where)})",
            highlight=False,
            soft_wrap=True,
        )
        raise typer.Exit(SOME_FAILED)


def plain(message: str) -> str:
    """``message`` printed as is: ``[fixed]``, ``[parameters]`` are not rich markup."""
    return escape(message)


# ---- option declarations ------------------------------------------------------------------------


def flag(*decls: str, help: str) -> Any:
    """A boolean flag: ``metavar=""`` so that --help shows ``--csv`` and not ``--csv <bool>``."""
    return typer.Option(*decls, metavar="", help=help)


class _FlagHelp:
    """Mixin: the --help option reads as a flag (typer shows ``--help <bool>``).

    Its default is False, not typer's None: a plain bool skips typer's pydantic coercion, so that
    ``anguilliform COMMAND --help`` (the group's absent --help is processed first) does not import
    pydantic."""

    def get_help_option(self, ctx: Any) -> Any:
        option = super().get_help_option(ctx)  # type: ignore[misc]
        if option is not None:
            option.metavar = ""
            option.default = False
        return option


class Command(_FlagHelp, TyperCommand):
    """A command whose --help line reads as a flag too."""


class Group(_FlagHelp, TyperGroup):
    """A command group whose --help line reads as a flag too."""


def _describe(lo: float, hi: float) -> str:
    return f"{lo} <= value <= {hi}"


def _number_parser(lo: float, hi: float, kind: type[float] | type[int]) -> Callable[[Any], Any]:
    """Parse one value of ``kind`` (int or float) and refuse one outside [lo, hi] or NaN.

    typer's own ``min=``/``max=`` check says only "Input should be less than or equal to 100":
    neither the value nor the whole range, and NaN reads as too large. Raised as BadParameter,
    typer prefixes the option's name: ``Invalid value for '--fps': 0 is not in the range
    1 <= value <= 120``, exit 2, before the command starts.
    """

    def parse(value: Any) -> float | int:
        number: float | int
        if isinstance(value, kind) and not isinstance(value, bool):  # a declared default
            number = value
        else:
            try:
                number = kind(value)
            except (TypeError, ValueError):
                noun = "an integer" if kind is int else "a number"
                raise typer.BadParameter(f"{value!r} is not {noun}") from None
        if number != number:  # NaN fails every comparison: say what it is
            raise typer.BadParameter(f"nan is not a number (allowed: {_describe(lo, hi)})")
        if not lo <= number <= hi:
            raise typer.BadParameter(f"{value} is not in the range {_describe(lo, hi)}")
        return number

    return parse


def ranged(
    *decls: str, lo: float, hi: float, help: str, kind: type[float] | type[int] = float
) -> Any:
    """An int or float option in [lo, hi]: typer's range (shown in --help as [lo<=x<=hi]) with an
    error that names the option, the value and the range."""
    return typer.Option(*decls, min=lo, max=hi, parser=_number_parser(lo, hi, kind), help=help)


def parse_floats(text: str) -> list[float]:
    """The numbers of a comma-separated option value ("2.575,2.7")."""
    return [float(x) for x in text.split(",")]


def floats_in(lo: float, hi: float, unit: str = "") -> Callable[[str], str]:
    """An option callback: every number of a comma-separated value in [lo, hi] (else exit 2)."""

    def check(text: str) -> str:
        try:
            values = parse_floats(text)
        except ValueError:
            raise typer.BadParameter(
                f"{text!r}: expected comma-separated numbers{f' ({unit})' if unit else ''}"
            ) from None
        for v in values:
            if v != v:
                raise typer.BadParameter(f"nan is not a number (allowed: {_describe(lo, hi)})")
            if not lo <= v <= hi:
                raise typer.BadParameter(f"{v} is not in the range {_describe(lo, hi)}")
        return text

    return check


SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", "-s", help="override a key: section.key=value (repeatable)"),
]
ReadingOpt = Annotated[
    str | None,
    typer.Option(
        "--reading",
        help="a reading overlay (anguilliform presets lists them; fitted to the published ratios)",
    ),
]
LocalJobsOpt = Annotated[
    int | None,
    ranged("--jobs", "-j", lo=1, hi=1024, kind=int, help="local processes (default: cores)"),
]
SchedulerOpt = Annotated[
    str | None, typer.Option("--scheduler", help="Dask scheduler, tcp://host:port")
]


# ---- shared steps -------------------------------------------------------------------------------


def parse_sets(sets: list[str] | None) -> dict[str, Any]:
    """``--set section.key=value`` items as a dict of overrides (values still strings)."""
    overrides: dict[str, Any] = {}
    for item in sets or []:
        if "=" not in item:
            fail(f"--set {item!r}: expected section.key=value (e.g. --set body.taper=0)")
        k, v = item.split("=", 1)
        overrides[k.strip()] = v.strip()
    return overrides


def reading_overrides_for(preset: str, reading: str | None) -> dict[str, Any]:
    """The overrides of a reading overlay applied to a preset ({} without --reading)."""
    if reading is None:
        return {}
    from ..config import ConfigError
    from ..experiments.readings import FITTED_LABEL, apply_reading, load_reading

    try:
        over = apply_reading(preset, load_reading(reading))
    except ConfigError as exc:
        fail(str(exc))
    err.print(f"reading {reading!r}: {FITTED_LABEL}, not the spec's defaults", highlight=False)
    return over


def print_metrics(metrics: dict[str, Any], title: str) -> None:
    """The metrics as a table (metric, value, unit) on stdout, then their ``notes`` (why a metric
    is null), one line each."""
    from ..analysis.metrics import METRIC_UNITS

    def cell(v: Any) -> str:
        return f"{v:.6g}" if isinstance(v, float) else str(v)

    rows: list[tuple[str, str, str]] = []
    for k, v in metrics.items():
        unit = METRIC_UNITS.get(k, "")
        if k == "notes":  # {metric: why it is null}: printed below the table
            continue
        if isinstance(v, dict):  # e.g. wave_speed_ratio_variants: one row per variant
            rows.extend((f"{k}.{sub}", cell(x), unit) for sub, x in v.items())
        else:
            rows.append((k, cell(v), unit))
    # every cell in full, never cut to "…": the value and unit columns as wide as their longest
    # cell, a name too long for a narrow terminal folded onto the next line
    table = Table(title=title, show_header=True, pad_edge=False)
    table.add_column("metric", overflow="fold")
    for i, name in ((1, "value"), (2, "unit")):
        table.add_column(
            name,
            justify="right" if name == "value" else "left",
            no_wrap=True,
            min_width=max([len(name), *(len(r[i]) for r in rows)]),
        )
    for row in rows:
        table.add_row(*row)
    out.print(table)
    for k, why in (metrics.get("notes") or {}).items():
        out.print(f"note: {k}: {why}", highlight=False, soft_wrap=True)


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
    from ..driver import open_result

    if not path.exists():
        fail(f"result file {str(path)!r} does not exist")
    if path.is_dir():
        fail(f"result file {str(path)!r} is a directory")
    try:
        return open_result(path)
    except (OSError, ValueError, KeyError) as exc:
        fail(f"cannot read {path}: {' '.join(str(exc).split())}")


class _StderrWarnings(logging.Handler):
    """A library warning printed as ``warning: ...`` on stderr (no logger name, no markup)."""

    def emit(self, record: logging.LogRecord) -> None:
        err.print(
            f"[yellow]warning:[/] {plain(record.getMessage())}", highlight=False, soft_wrap=True
        )


def warnings_to_stderr(logger: str) -> None:
    """Show the library's warnings (e.g. a skipped journal line) on stderr, once per logger."""
    lg = logging.getLogger(logger)
    if not any(isinstance(h, _StderrWarnings) for h in lg.handlers):
        lg.addHandler(_StderrWarnings(logging.WARNING))
        lg.propagate = False
