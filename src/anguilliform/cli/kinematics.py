"""``anguilliform kinematics``: model midlines out (export), measured midlines in (analyse), and
the two side by side (compare); docs/kinematics.md."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from ._common import Group, check_writable, fail, fail_write, flag, out, ranged, read_result

kinematics_app = typer.Typer(
    cls=Group, no_args_is_help=True, help="Midlines: export a run's, analyse a tracked one."
)

FrequencyOpt = Annotated[
    float | None,
    ranged(
        "--frequency", "-f", lo=1e-3, hi=1e3, help="tail-beat frequency (Hz; default: estimated)"
    ),
]
NoiseOpt = Annotated[
    float | None,
    ranged(
        "--noise",
        lo=0.0,
        hi=1e12,
        help="tracking noise per coordinate, the file's length unit (default: GCV; 0: exact)",
    ),
]
StartOpt = Annotated[
    float, ranged("--start", lo=0.0, hi=0.9, help="head end of the wave region (BL)")
]


def _midline_table(path: Path) -> Any:
    from ..analysis.midline import read_midline

    if not path.exists():
        fail(f"midline file {str(path)!r} does not exist")
    try:
        return read_midline(path)
    except (OSError, ValueError, KeyError) as exc:
        fail(f"cannot read {path}: {' '.join(str(exc).split())}")


def _analyse(table: Any, **kw: Any) -> dict[str, Any]:
    import numpy as np

    from ..analysis.kinematics import analyse_midline

    try:
        return analyse_midline(table, **kw)
    except (ValueError, np.linalg.LinAlgError) as exc:
        fail(f"cannot analyse the midline: {exc}")


def _scalars(res: dict[str, Any]) -> dict[str, Any]:
    from ..analysis.kinematics import KINEMATICS_UNITS

    return {k: res[k] for k in KINEMATICS_UNITS}


def _cell(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def export_cmd(
    path: Annotated[Path, typer.Argument(help="result file (.nc)")],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="midline file: .csv (long), .nc or .h5")
    ] = Path("midline.csv"),
) -> None:
    """Write a run's midline (head end, joints, tail end): time, arclength, x, y in s and m."""
    from ..analysis.midline import model_midline, write_midline

    if output.suffix.lower() not in (".csv", ".nc", ".h5"):
        fail(f"--output {str(output)!r}: must end in .csv, .nc or .h5")
    check_writable(output, "--output")
    res = read_result(path)
    mid = model_midline(res.dataset, res.config)
    try:
        write_midline(mid, output)
    except OSError as exc:
        fail_write(exc, output)
    out.print(f"wrote {output} ({mid.sizes['time']} frames x {mid.sizes['point']} points)")


def analyse_cmd(
    path: Annotated[Path, typer.Argument(help="midline file (.csv long format, .nc, .h5)")],
    frequency: FrequencyOpt = None,
    noise: NoiseOpt = None,
    start: StartOpt = 0.1,
    as_json: Annotated[bool, flag("--json", help="print one JSON object (with units)")] = False,
) -> None:
    """Wave speed, wavelength, amplitudes, swimming speed and slip of a midline (lengths in BL)."""
    import numpy as np

    from ..analysis.kinematics import KINEMATICS_UNITS

    res = _analyse(_midline_table(path), frequency=frequency, noise=noise, start=start)
    if as_json:
        doc = {
            **_scalars(res),
            **{k: np.asarray(res[k]).tolist() for k in ("s", "amplitude", "s_wave")},
            **{k: np.asarray(res[k]).tolist() for k in ("t_convex", "t_concave")},
            "units": {
                **KINEMATICS_UNITS,
                "s": "BL",
                "amplitude": "BL",
                "s_wave": "BL",
                "t_convex": "s",
                "t_concave": "s",
            },
        }
        sys.stdout.write(json.dumps(doc) + "\n")
        return
    table = Table(title=f"kinematics of {path.name}")
    for col in ("metric", "value", "unit"):
        table.add_column(col, justify="right" if col == "value" else "left")
    for k, v in _scalars(res).items():
        table.add_row(k, _cell(v), KINEMATICS_UNITS[k])
    out.print(table)
    env = Table(title="lateral amplitude envelope")
    env.add_column("s (BL)", justify="right")
    env.add_column("amplitude (BL)", justify="right")
    for s, a in zip(res["s"], res["amplitude"], strict=True):
        env.add_row(f"{s:.3f}", f"{a:.4f}")
    out.print(env)


def compare_cmd(
    midline: Annotated[Path, typer.Argument(help="measured midline file")],
    run: Annotated[Path, typer.Argument(help="result file (.nc)")],
    output: Annotated[Path | None, typer.Option("-o", "--output", help="figure (.png)")] = None,
    frequency: FrequencyOpt = None,
    noise: NoiseOpt = None,
    start: StartOpt = 0.1,
) -> None:
    """The animal's and the model's analyses side by side (table; figure with -o)."""
    from ..analysis.kinematics import KINEMATICS_UNITS, analyse_midline
    from ..analysis.midline import midline_table, model_midline

    if output is not None:
        check_writable(output, "--output")
    animal = _analyse(_midline_table(midline), frequency=frequency, noise=noise, start=start)
    res = read_result(run)
    tab = midline_table(model_midline(res.dataset, res.config))
    model = analyse_midline(tab, frequency=res.config.frequency, noise=0.0, start=start)
    run_metrics = res.metrics()
    table = Table(title=f"{midline.name} (animal) and {run.name} (model)")
    for col in ("metric", "animal", "model", "model run metric", "unit"):
        table.add_column(col, justify="left" if col in ("metric", "unit") else "right")
    for k in _scalars(animal):
        rm = run_metrics.get(k)
        table.add_row(
            k,
            _cell(animal[k]),
            _cell(model[k]),
            _cell(rm) if rm is not None else "",
            KINEMATICS_UNITS[k],
        )
    out.print(table)
    if output is not None:
        from ..viz._save import save_png
        from ..viz.kinematics import plot_kinematics_comparison

        try:
            save_png(plot_kinematics_comparison(animal, model), output, dpi=120)
        except OSError as exc:
            fail_write(exc, output)
        out.print(f"wrote {output}")


kinematics_app.command("export")(export_cmd)
kinematics_app.command("analyse")(analyse_cmd)
kinematics_app.command("compare")(compare_cmd)
