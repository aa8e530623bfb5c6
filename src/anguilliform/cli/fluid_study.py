"""``anguilliform fluid-study``: control and the source's experiments in resistive, combined and
Navier-Stokes water, with the stiffness and frequency sweeps of Tytell et al. (2010)
(a thin call of :mod:`anguilliform.experiments.ns_study`; docs/three_fluids.md)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from ..experiments.ns_study import FLUIDS, LIMITS, Settings
from ._common import err, fail, fail_write, flag, out, plain, ranged, some_failed

__all__ = ["fluid_study_cmd"]


def _limited(name: str, *decls: str, help: str, kind: type[float] | type[int] = float) -> Any:
    """The option of the study's setting ``name``, in its range (ns_study.LIMITS)."""
    lo, hi, _unit = LIMITS[name]
    return ranged(*decls, lo=lo, hi=hi, kind=kind, help=help)


def fluid_study_cmd(
    output: Annotated[Path, typer.Option("-o", "--output", help="output directory")] = Path(
        "fluid_study"
    ),
    cells: Annotated[
        int, _limited("cells", "--cells", kind=int, help="Navier-Stokes cells per body length")
    ] = Settings.cells,
    t_end: Annotated[
        float, _limited("t_end", "--t-end", help="every run from rest to this time (s)")
    ] = Settings.t_end,
    viscosity: Annotated[
        float, _limited("viscosity", "--viscosity", help="viscosity of every fluid (Pa s)")
    ] = Settings.viscosity,
    lattice_viscosity: Annotated[
        float,
        _limited(
            "lattice_viscosity", "--lattice-viscosity", help="Navier-Stokes nu dt/dx^2 (sets dt)"
        ),
    ] = Settings.lattice_viscosity,
    jobs: Annotated[
        int, ranged("--jobs", "-j", lo=1, hi=1024, kind=int, help="parallel processes")
    ] = 1,
    only: Annotated[
        str | None, typer.Option("--only", help="comma-separated experiments (default: all 13)")
    ] = None,
    fluids: Annotated[
        str,
        typer.Option("--fluids", help=f"comma-separated: {', '.join(FLUIDS)}"),
    ] = ",".join(FLUIDS),
    no_sweeps: Annotated[
        bool, flag("--no-sweeps", help="skip the stiffness and frequency sweeps on control")
    ] = False,
    from_json: Annotated[
        Path | None,
        typer.Option("--from-json", help="redraw the report from a study's JSON (no runs)"),
    ] = None,
) -> None:
    """Run control and the source's experiments in resistive, combined and Navier-Stokes water
    (same activation, same water, from rest to --t-end) and the Tytell et al. (2010) sweeps;
    write three_fluids.json, three_fluids.md and figures/three_fluids_*.png under -o."""
    from ..experiments.ns_report import write_study
    from ..experiments.ns_study import run_counts

    if from_json is not None:
        try:
            study = json.loads(from_json.read_text())
        except (OSError, ValueError) as exc:
            fail(f"--from-json {from_json}: cannot read a study ({exc})")
    else:
        try:
            settings = Settings(
                cells=cells,
                t_end=t_end,
                viscosity=viscosity,
                lattice_viscosity=lattice_viscosity,
                fluids=tuple(fluids.split(",")),
                sweeps=not no_sweeps,
            )
        except ValueError as exc:
            fail(str(exc))

        study = _run(settings, only, jobs)
    try:
        paths = write_study(study, output)
    except OSError as exc:
        fail_write(exc, output)
    for p in paths:
        out.print(plain(f"wrote {p}"), highlight=False)
    n, failed = run_counts(study)
    some_failed(failed, n, "runs", str(output / "three_fluids.md"))


def _run(settings: Settings, only: str | None, jobs: int) -> dict[str, Any]:
    """The study's runs, progress on a terminal; one-line errors and the interrupt exit codes."""
    from ..experiments._workers import Interrupted, interrupts
    from ..experiments.ns_study import run_study

    def progress(k: int, n: int, row: dict) -> None:
        if sys.stderr.isatty():
            note = f" failed: {row['error']}" if "error" in row else ""
            err.print(plain(f"[{k}/{n}] {row['preset']} {row['fluid']} {row['extra'] or ''}"
                            f" {row.get('cpu_s', 0):.0f} s CPU{note}"), highlight=False)  # fmt: skip

    with interrupts():
        try:
            return run_study(settings, tuple(only.split(",")) if only else None, jobs, progress)
        except ValueError as exc:
            fail(str(exc))
        except Interrupted as exc:
            fail(f"interrupted ({exc.signal_name}): no study written", exc.exit_code)
