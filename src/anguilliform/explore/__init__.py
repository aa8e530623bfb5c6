"""``anguilliform explore``: the swimmer in the browser, a local Panel (Bokeh server) application.

:func:`serve` starts the worker process (:mod:`.worker`, managed by :class:`.runner.Runner`), asks
it for the control run at once, and serves the page (:class:`.app.Explorer`, one per browser
session) until interrupted. Results are cached by configuration hash in a temporary directory,
removed when the server stops (Ctrl-C or SIGTERM). docs/explore.md describes the page.
"""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
from pathlib import Path

__all__ = ["serve"]


def _stop(signum: int, frame: object) -> None:
    """SIGTERM stops the server as Ctrl-C does (the worker and the cache are removed)."""
    raise KeyboardInterrupt


def serve(port: int, host: str, reading: str | None, show: bool) -> None:
    """Serve the explorer on ``host:port`` (blocks until SIGINT or SIGTERM)."""
    os.environ.setdefault("BOKEH_RESOURCES", "server")  # the page's scripts from this server only
    import panel as pn

    from . import controls
    from .app import Explorer, control_config
    from .runner import Runner

    cache = Path(tempfile.mkdtemp(prefix="anguilliform-explore-"))
    runner = Runner(cache)
    runner.request("startup", control_config(reading or controls.NO_READING))
    local = ("127.0.0.1", "localhost")
    origins = [f"{h}:{port}" for h in local] if host in (*local, "::1") else ["*"]
    signal.signal(signal.SIGTERM, _stop)
    try:
        pn.serve(
            {"/": lambda: Explorer(runner, reading).view()},
            port=port,
            address=host,
            websocket_origin=origins,
            show=show,
            title="anguilliform explore",
            threaded=False,
            check_unused_sessions=2000,  # a closed page's session (and its runs) goes soon
            unused_session_lifetime=2000,
        )
    except KeyboardInterrupt:
        pass
    finally:
        runner.close()
        shutil.rmtree(cache, ignore_errors=True)
