"""The water-inertia study: control and every experiment under Taylor's resistive fluid and
under the combined resistive + Lighthill reactive fluid (docs/fluid.md).

Rerun with ``python -m anguilliform.experiments.fluid_study [--out docs]``: writes ``fluid_study.json``, the
markdown table ``fluid_study.md`` and the figure ``figures/fluid_phase_lag.png`` under ``--out``.
:func:`report_section` returns the markdown for a report.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .._io import ArgumentParser, write_text_atomic
from ..config import load_config
from ..driver import Result, simulate

__all__ = ["EXPERIMENTS", "compare", "main", "report_section"]

EXPERIMENTS = (
    "control",
    "turn",
    "no_fluid",
    "stiff",
    "no_taper",
    "no_damping",
    "no_lv",
    "no_lv_half",
    "no_length",
    "no_velocity",
    "no_length_half",
    "no_velocity_half",
    "freq_2hz",
)
KEYS = (
    "wave_speed_ratio",
    "swim_speed",
    "slip",
    "head_amplitude",
    "tail_amplitude",
    "phase_lag_24",
    "phase_lag_76",
    "work_net",
)
HEAD = ("ratio", "speed BL/s", "slip", "head amp", "tail amp", "lag 24 %", "lag 76 %", "work mJ")
LAMPREY = {"phase_lag_24": 0.10, "phase_lag_76": 0.23}


def _run(name: str, model: str) -> Result:
    return simulate(load_config(name, {"fluid.model": model}))


def compare(
    names: tuple[str, ...] = EXPERIMENTS,
) -> tuple[dict[str, dict[str, dict[str, Any]]], dict[str, Result]]:
    """Metrics of every preset under 'resistive' and 'combined'; and the control runs for figures."""
    table: dict[str, dict[str, dict[str, Any]]] = {}
    keep: dict[str, Result] = {}
    for name in names:
        table[name] = {}
        for model in ("resistive", "combined"):
            res = _run(name, model)
            m = res.metrics()
            table[name][model] = {k: m.get(k) for k in KEYS} | {
                "steady_reached": m.get("steady_reached")
            }
            if name == "control":
                keep[model] = res
    return table, keep


def _fmt(k: str, v: Any) -> str:
    if v is None:
        return "–"
    if k == "work_net":
        return f"{1e3 * v:.3f}"
    return f"{v:.3f}"


def markdown_table(table: dict[str, dict[str, dict[str, Any]]]) -> str:
    lines = [
        "| preset | fluid | " + " | ".join(HEAD) + " |",
        "|---|---|" + "---|" * len(HEAD),
    ]
    for name, rows in table.items():
        for model, label in (("resistive", "resistive"), ("combined", "**combined**")):
            r = rows[model]
            cells = " | ".join(_fmt(k, r[k]) for k in KEYS)
            lines.append(f"| {name if model == 'resistive' else ''} | {label} | {cells} |")
    lines.append("| lamprey | | 0.72 ± 0.07 | | | | | 0.10 | 0.23 | |")
    return "\n".join(lines)


def answer(table: dict[str, dict[str, dict[str, Any]]]) -> str:
    """The one-sentence answer to the source's question, from the control rows."""
    r, c = table["control"]["resistive"], table["control"]["combined"]
    slower = c["wave_speed_ratio"] is not None and c["wave_speed_ratio"] < 1.0
    lam_rise = LAMPREY["phase_lag_76"] - LAMPREY["phase_lag_24"]
    rise_r = r["phase_lag_76"] - r["phase_lag_24"]
    rise_c = c["phase_lag_76"] - c["phase_lag_24"]
    d_r = sum(abs(r[k] - v) for k, v in LAMPREY.items())
    d_c = sum(abs(c[k] - v) for k, v in LAMPREY.items())
    level = "closer to" if d_c < d_r else "further from"
    rise = "closer to" if abs(rise_c - lam_rise) < abs(rise_r - lam_rise) else "further from"
    whole = {
        ("closer to", "closer to"): "moves towards the lamprey's",
        ("further from", "further from"): "moves away from the lamprey's",
    }.get((level, rise), "does not move towards the lamprey's as a whole")
    return (
        f"With the water's inertia (combined fluid, control c_ζ) the curvature wave "
        f"{'still travels slower' if slower else 'no longer travels slower'} than the activation "
        f"wave (ratio {c['wave_speed_ratio']:.3f}, resistive {r['wave_speed_ratio']:.3f}), and the "
        f"phase-lag profile {whole}: its head-to-tail rise "
        f"({rise_c:.3f}; resistive {rise_r:.3f}) comes {rise} the animal's {lam_rise:.2f}, but the "
        f"lags themselves ({c['phase_lag_24']:.3f} → {c['phase_lag_76']:.3f}; resistive "
        f"{r['phase_lag_24']:.3f} → {r['phase_lag_76']:.3f}) end up {level} its 0.10 → 0.23."
    )


def figure(keep: dict[str, Result], path: Path) -> Path:
    """Phase lag vs position: control under resistive and combined fluid, and the lamprey data
    (drawn by :func:`anguilliform.viz.fluid.plot_water_phase_lag`), written to ``path``."""
    from ..viz._save import save_png
    from ..viz.fluid import plot_water_phase_lag

    return save_png(plot_water_phase_lag(keep), path, dpi=110)


def report_section(table: dict[str, dict[str, dict[str, Any]]]) -> str:
    """Markdown: the table and the answer (for docs/fluid.md or a reproduction report)."""
    return (
        "## Water inertia: resistive vs combined\n\n"
        + markdown_table(table)
        + "\n\n"
        + answer(table)
        + "\n"
    )


def main(argv: list[str] | None = None) -> None:
    ap = ArgumentParser(prog="python -m anguilliform.experiments.fluid_study")
    ap.add_argument("--out", default="docs", help="directory for the table, json and figure")
    ap.add_argument("--presets", nargs="*", default=list(EXPERIMENTS))
    args = ap.parse_args(argv)
    out = Path(args.out)
    table, keep = compare(tuple(args.presets))
    write_text_atomic(out / "fluid_study.json", json.dumps(table, indent=1) + "\n")
    write_text_atomic(out / "fluid_study.md", report_section(table))
    if keep:
        figure(keep, out / "figures" / "fluid_phase_lag.png")
    print(report_section(table))


if __name__ == "__main__":
    main()
