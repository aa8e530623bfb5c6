"""``anguilliform plot`` and ``anguilliform animate``: figures and animations from result files."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from ._common import check_writable, fail, fail_write, flag, out, ranged, read_result


def plot_cmd(
    path: Annotated[Path, typer.Argument(help="result file (.nc)")],
    snapshots: Annotated[bool, flag("--snapshots", help="centreline over the last cycle")] = False,
    waves: Annotated[bool, flag("--waves", help="activation and curvature waves")] = False,
    muscles: Annotated[bool, flag("--muscles", help="muscle force and length")] = False,
    phase: Annotated[bool, flag("--phase", help="phase lag against position")] = False,
    path_: Annotated[bool, flag("--path", help="centre-of-mass path")] = False,
    vorticity: Annotated[
        bool, flag("--vorticity", help="wake: vorticity with the body (navier_stokes runs)")
    ] = False,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="PNG (one plot) or stem")
    ] = None,
) -> None:
    """Draw figures from a result file."""
    from ..viz.accessor import figure_maker

    res = read_result(path)
    chosen = [
        k
        for k, v in (
            ("snapshots", snapshots),
            ("waves", waves),
            ("muscles", muscles),
            ("phase", phase),
            ("path", path_),
            ("vorticity", vorticity),
        )
        if v
    ]
    chosen = chosen or ["snapshots"]
    targets = {}
    for kind in chosen:
        if output is not None and len(chosen) == 1:
            targets[kind] = output
        else:
            stem = output.with_suffix("") if output else path.with_suffix("")
            targets[kind] = Path(f"{stem}_{kind}.png")
        check_writable(targets[kind], "--output")
    for kind, target in targets.items():
        try:
            fig = figure_maker(kind)(res)  # the figures of Result.plot
        except ValueError as exc:
            fail(f"--{kind}: {exc}")
        try:
            fig.savefig(target, dpi=120)
        except OSError as exc:
            fail_write(exc, target)
        out.print(f"wrote {target}")


def _mp4_writer() -> bool:
    """True if imageio can write MP4: the pyav plugin, or imageio-ffmpeg with its ffmpeg binary."""
    import importlib.util

    if importlib.util.find_spec("av") is not None:
        return True
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # not installed, or no binary found
        return False
    return True


def animate_cmd(
    path: Annotated[Path, typer.Argument(help="result file (.nc)")],
    output: Annotated[
        Path, typer.Option("-o", "--output", help=".gif (or .mp4 with an ffmpeg writer)")
    ] = Path("swim.gif"),
    fps: Annotated[int, ranged("--fps", lo=1, hi=120, kind=int, help="frames per second")] = 20,
    every: Annotated[
        int, ranged("--every", lo=1, hi=10_000, kind=int, help="use every k-th output sample")
    ] = 5,
) -> None:
    """Animate a run: the body in the lab frame, muscles coloured, centre-of-mass trail (and
    the wake's vorticity for a navier_stokes run)."""
    from ..viz.plotting import animate

    if output.suffix not in (".gif", ".mp4"):
        fail(f"--output {str(output)!r}: must end in .gif or .mp4")
    if output.suffix == ".mp4" and not _mp4_writer():
        fail(
            f"--output {str(output)!r}: writing MP4 needs ffmpeg (pip install imageio-ffmpeg, "
            "or av); write a .gif instead"
        )
    check_writable(output, "--output")
    res = read_result(path)
    try:
        n = animate(res, output, fps=fps, every=every, progress=sys.stderr.isatty())
    except OSError as exc:
        fail_write(exc, output)
    out.print(f"wrote {output} ({n} frames)")
