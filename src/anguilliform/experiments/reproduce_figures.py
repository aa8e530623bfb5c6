"""The source's figures in the reproduction report, redrawn from the run files, each with what to
look for (:func:`figures_section`, called by :func:`.reproduce_report.write_report`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .report import Report, save_figure

__all__ = ["figures_section"]

#: Figures of single experiments: (run, figure of the source), waves always, snapshots too
#: for Figs. 13 and 16.
_EXPERIMENT_FIGURES = (
    ("no_fluid", 12),
    ("no_taper", 12),
    ("no_damping", 12),
    ("no_lv", 13),
    ("no_lv_half", 13),
    ("no_length", 14),
    ("no_velocity", 14),
    ("freq_2hz", 16),
)


def figures_section(doc: Report, exp: list[str], results: dict[str, Any], figs: Path) -> None:
    """The source's figures, redrawn from the run files, each with what to look for."""
    from ..viz import plotting

    doc.h(2, "Figures")

    def save(fig: Any, name: str, caption: str, alt: str | None = None) -> None:
        save_figure(doc, figs, fig, name, caption, alt)

    if "control" in results:
        _control_figures(save, results["control"])
    for n, fig_no in _EXPERIMENT_FIGURES:
        if n not in results:
            continue
        save(
            plotting.plot_waves(results[n]),
            f"{n}_waves",
            f"[Fig. {fig_no}] {n}: activation and curvature waves. Compare the slope of the "
            "curvature loci with the control's (ratio in the title).",
            f"Activation bars and loci of maximal curvature of the {n} run over one cycle.",
        )
        if fig_no in (13, 16):
            save(
                plotting.plot_snapshots(results[n]),
                f"{n}_snapshots",
                f"[Fig. {fig_no}] {n}: body shapes over the last cycle; compare with the "
                "control's amplitude and wavelength.",
                f"Centreline snapshots of the {n} run over one cycle.",
            )
    _comparison_figures(save, exp, results)
    _muscle_figures(save)


def _control_figures(save: Any, r: Any) -> None:
    """Figs. 9 and 11 of the control run."""
    from ..viz import plotting

    save(
        plotting.plot_snapshots(r),
        "control_snapshots",
        "[Fig. 9] control: centreline over the last cycle, active segments marked, head "
        "shaded. Look for the amplitude growing from head to tail.",
        "Snapshots of the control swimmer's centreline over one cycle, left and right active "
        "segments in red and blue.",
    )
    save(
        plotting.plot_waves(r),
        "control_waves",
        "[Fig. 11 right] control: activation and curvature waves. Look at the slopes: the "
        "curvature wave is slower than the activation wave.",
        "Activation bars and loci of maximal convex and concave curvature against position and "
        "time over the last cycle of the control run.",
    )
    save(
        plotting.plot_muscles(r),
        "control_muscles",
        "[Fig. 11 left] control: muscle force and length, mid-body and tail. Look for force "
        "rising while the muscle still lengthens (active lengthening) at the tail.",
        "Muscle force and length over two cycles at a mid-body and a tail joint, with "
        "activation bars.",
    )


def _comparison_figures(save: Any, exp: list[str], results: dict[str, Any]) -> None:
    """Figs. 15, 17 and 10: phase lags of every experiment, work, the turn's path."""
    from ..viz import plotting

    lag_runs = [results[n] for n in exp if n in results and n != "no_fluid"]
    if lag_runs:
        save(
            plotting.plot_phase(lag_runs),
            "phase_lags",
            "[Fig. 15] phase lag (activation onset to maximal convex curvature) against "
            "position, all experiments (no_fluid omitted: it does not swim). Look for the rise "
            "from head to tail and compare with the lamprey points.",
            "Phase lag in cycles against position along the body for every experiment, with two "
            "lamprey data points at 24 and 76 percent of the body.",
        )
    work_runs = [results[n] for n in ("control", "no_lv", "no_lv_half") if n in results]
    if work_runs:
        save(
            plotting.plot_work(work_runs),
            "work",
            "[Fig. 17] work per joint over a cycle with and without length/velocity dependence; "
            "work time course at joints 3 and 18. Look at where along the body the muscles do "
            "negative work.",
            "Net muscle work per joint for control, no_lv and no_lv_half, and the work time course "
            "at a head and a tail joint.",
        )
    if "turn" in results:
        save(
            plotting.plot_path(results["turn"]),
            "turn_path",
            "[Fig. 10] turn: path of the centre of mass. Look for a circle of constant radius "
            "(a steady turn).",
            "Path of the centre of mass of the turning swimmer in the plane.",
        )


def _muscle_figures(save: Any) -> None:
    """Figs. 5 and 7: the muscle model alone (computed here, not from run files)."""
    from ..viz import plotting
    from .protocols import isometric, sine

    save(
        plotting.plot_isometric(isometric()),
        "muscle_isometric",
        "[Fig. 5 left] muscle alone: isometric tetanus at three lengths. Look for the "
        "highest force at the middle length.",
        "Muscle stress against time during a 0.36 s tetanus at 2.575, 2.7 and 2.825 mm.",
    )
    save(
        plotting.plot_sine(sine(phases=(0.0, 0.1, 0.3, 0.5))),
        "muscle_sine",
        "[Fig. 5 right, 7] muscle alone: sinusoidal length change at four stimulus phases. "
        "Look at how the force peak shifts with the phase.",
        "Muscle length and force over a sinusoidal length cycle for stimulus phases 0, 0.1, "
        "0.3 and 0.5.",
    )
