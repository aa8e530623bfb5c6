"""``anguilliform warmup``: compile the kernels into numba's cache before the first run."""

from __future__ import annotations

from typing import Annotated

import typer

from ._common import err, fail, out, plain


def warmup(
    method: Annotated[
        list[str] | None,
        typer.Option(
            "--method",
            "-m",
            help="a compiled method to warm (repeatable; default: dopri5, ark4, rkc and rosw)",
        ),
    ] = None,
    preset: Annotated[
        list[str] | None,
        typer.Option(
            "--preset",
            "-p",
            help="a preset or TOML file whose force terms to compile (repeatable; default: "
            "control; the right-hand side compiles per combination of terms switched on)",
        ),
    ] = None,
) -> None:
    """Compile the right-hand side and the integrators once, so that the first run does not.

    Run it once after installing (about 15-30 s of CPU per method on an empty cache, a second
    when the cache is warm). A failure here changes nothing else: the run compiles on first use.
    """
    from ..driver.warmup import WARMUP_METHODS, warm_kernels

    methods = method or list(WARMUP_METHODS)
    for m in methods:
        if m not in WARMUP_METHODS:
            fail(f"--method {m!r}: not a compiled method (allowed: {', '.join(WARMUP_METHODS)})")

    presets = preset or ["control"]
    from ..config import load_config

    for name in presets:
        try:
            load_config(name)
        except Exception as exc:  # an unknown preset or a bad file, before any compilation
            fail(f"--preset {name!r}: {plain(str(exc)).splitlines()[0]}")
    failed = False
    for name in presets:
        prefix = "" if presets == ["control"] else f"{name}: "

        def report(m: str, cpu: float, error: BaseException | None, prefix: str = prefix) -> None:
            if error is None:
                out.print(f"{prefix}{m}: ready ({cpu:.1f} s CPU)", highlight=False)
            else:
                err.print(f"[yellow]warning:[/] {prefix}{m}: not compiled ahead ({error}); it "
                          "will compile on first use", highlight=False, soft_wrap=True)  # fmt: skip

        results = warm_kernels(methods, report, preset=name)
        failed = failed or any(v is None for v in results.values())
    if failed:
        raise typer.Exit(1)
