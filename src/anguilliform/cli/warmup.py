"""``anguilliform warmup``: compile the kernels into numba's cache before the first run."""

from __future__ import annotations

from typing import Annotated

import typer

from ._common import err, fail, out


def warmup(
    method: Annotated[
        list[str] | None,
        typer.Option(
            "--method",
            "-m",
            help="a compiled method to warm (repeatable; default: dopri5, ark4, rkc and rosw)",
        ),
    ] = None,
) -> None:
    """Compile the right-hand side and the integrators once, so that the first run does not.

    Run it once after installing (about 20-40 s of CPU per method on an empty cache, a second
    when the cache is warm). A failure here changes nothing else: the run compiles on first use.
    """
    from ..driver.warmup import WARMUP_METHODS, warm_kernels

    methods = method or list(WARMUP_METHODS)
    for m in methods:
        if m not in WARMUP_METHODS:
            fail(f"--method {m!r}: not a compiled method (allowed: {', '.join(WARMUP_METHODS)})")

    def report(m: str, cpu: float, error: BaseException | None) -> None:
        if error is None:
            out.print(f"{m}: ready ({cpu:.1f} s CPU)", highlight=False)
        else:
            err.print(f"[yellow]warning:[/] {m}: not compiled ahead ({error}); it will compile "
                      "on first use", highlight=False, soft_wrap=True)  # fmt: skip

    results = warm_kernels(methods, report)
    if any(v is None for v in results.values()):
        raise typer.Exit(1)
