"""``anguilliform config show``: a preset's (or file's) resolved configuration, as TOML that
``anguilliform run`` reads back, every key with its unit and the paper's symbol as a comment."""

from __future__ import annotations

import shlex
import sys
from typing import Annotated

import typer

from ._common import Command, Group, ReadingOpt, SetOpt, fail, parse_sets, reading_overrides_for

config_app = typer.Typer(
    cls=Group, no_args_is_help=True, help="Inspect configurations: presets, files, overrides."
)


@config_app.command("show", cls=Command)
def config_show(
    name: Annotated[str, typer.Argument(help="preset name or TOML file")],
    set_: SetOpt = None,
    reading: ReadingOpt = None,
) -> None:
    """Print the resolved configuration (extends chain, reading and --set applied) as TOML, each
    key with its unit and paper symbol as a trailing comment; `anguilliform run` accepts it back
    (`config show control --set body.taper=0 > mine.toml && anguilliform run mine.toml`)."""
    from .._version import __version__
    from ..config import ConfigError, load_config
    from ..config.symbols import annotated_toml

    overrides = {**reading_overrides_for(name, reading), **parse_sets(set_)}
    try:
        config = load_config(name, overrides)
    except ConfigError as exc:
        fail(str(exc))
    args = [name, *(a for k, v in parse_sets(set_).items() for a in ("--set", f"{k}={v}"))]
    if reading is not None:
        args += ["--reading", reading]
    header = (
        f"anguilliform config show {' '.join(shlex.quote(a) for a in args)}\n"
        f"anguilliform {__version__}; SI units, the paper's symbol in parentheses"
    )
    sys.stdout.write(annotated_toml(config, header))
