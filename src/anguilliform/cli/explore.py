"""``anguilliform explore``: the live swimmer in the browser (Panel is imported only here, when
the command runs, so that ``anguilliform --help`` stays fast)."""

from __future__ import annotations

import importlib.util
from typing import Annotated

import typer

from ._common import ReadingOpt, err, fail, flag, out, ranged

#: The loopback addresses: anything else opens the explorer to the network.
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def explore_cmd(
    port: Annotated[int, ranged("--port", lo=1, hi=65535, kind=int, help="TCP port")] = 5006,
    host: Annotated[
        str, typer.Option("--host", help="address to bind (default: this machine only)")
    ] = "127.0.0.1",
    reading: ReadingOpt = None,
    browser: Annotated[
        bool, flag("--browser/--no-browser", help="open the page in the browser (default: yes)")
    ] = True,
) -> None:
    """Serve the swimmer in the browser: the animated body, the passage and phase-lag figures and
    the metrics beside the source's values, with sliders for the parameters. Every change runs in
    a worker process; Ctrl-C stops the server."""
    if importlib.util.find_spec("panel") is None:
        fail("explore needs Panel: pip install 'anguilliform[explore]'")
    if reading is not None:
        from ..experiments.readings import list_readings

        if reading not in list_readings():
            fail(f"--reading {reading!r}: no such reading (readings: {', '.join(list_readings())})")
    if host not in LOOPBACK:
        err.print(
            f"[yellow]warning:[/] --host {host}: the explorer is open to every machine that can "
            "reach this address, and each visitor can start simulations here",
            highlight=False,
            soft_wrap=True,
        )
    from ..explore import serve

    out.print(
        f"anguilliform explore: http://{'localhost' if host in LOOPBACK else host}:{port}/ (Ctrl-C stops it)",
        highlight=False,
    )
    try:
        serve(port, host, reading, browser)
    except OSError as exc:  # e.g. the port is taken
        fail(f"--host {host} --port {port}: cannot serve there ({exc.strerror or exc})")
