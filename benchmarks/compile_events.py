"""Every numba compilation of one CLI command, with its CPU time, on whatever cache is set:

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/compile_events.py run control -o /tmp/x.nc \
        --overwrite [--out compile_events.txt]

A ``numba.core.event`` listener on ``numba:compile`` times each compilation with
``time.process_time``; a compilation nested in another (a callee typed while its caller is) is
subtracted from its parent ("self" time), so the self times add up to the CPU time spent
compiling. Writes one line per specialisation (self s, total s, function, argument types),
largest first, after the command ends. On an empty cache (a fresh ``NUMBA_CACHE_DIR``) it lists
what a first run compiles; on a warm one, nothing.
"""

from __future__ import annotations

import atexit
import sys
import time
from typing import Any

from numba.core import event

_stack: list[list[Any]] = []
_rows: list[tuple[float, float, str, str]] = []


class _Timer(event.Listener):
    def on_start(self, ev: event.Event) -> None:
        _stack.append([ev.data, time.process_time(), 0.0])

    def on_end(self, ev: event.Event) -> None:
        data, t0, nested = _stack.pop()
        total = time.process_time() - t0
        if _stack:
            _stack[-1][2] += total
        fn = getattr(data["dispatcher"], "py_func", data["dispatcher"])
        name = f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', fn)}"
        _rows.append((total - nested, total, name, str(data.get("args"))[:100]))


def _report(path: str | None) -> None:
    rows = sorted(_rows, reverse=True)
    lines = [
        f"{len(rows)} compilations, self CPU sum {sum(r[0] for r in rows):.1f} s, "
        f"process CPU {time.process_time():.1f} s"
    ] + [f"{s:7.2f} {t:7.2f} {n} {a}" for s, t, n, a in rows]
    text = "\n".join(lines) + "\n"
    if path is None:
        sys.stderr.write(text)
    else:
        with open(path, "w") as f:
            f.write(text)


def main() -> None:
    args = sys.argv[1:]
    path = None
    if "--out" in args:
        i = args.index("--out")
        path = args[i + 1]
        del args[i : i + 2]
    event.register("numba:compile", _Timer())
    atexit.register(_report, path)
    from anguilliform.cli import app

    app(args, prog_name="anguilliform")


if __name__ == "__main__":
    main()
