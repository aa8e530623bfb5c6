"""Report sections beyond the source: the central pattern generator with edge-cell feedback
(docs/cpg.md: gains, entrainment, a push mid-swim) and the water-inertia study (docs/fluid.md)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .report import Report, save_figure
from .runs import RunSpec

__all__ = ["cpg_frequency", "extension_section", "water_section"]


def cpg_frequency(res: Any, window: float = 4.0) -> float:
    """Mean oscillator frequency (Hz) over the last ``window`` seconds, mean over the chain.

    Not the ``cpg_frequency`` metric (which spans the last activation cycle): under a forcing at
    another frequency the window must be several forcing periods long to tell locking."""
    ds = res.dataset
    t = ds["time"].values
    th = ds["cpg_phase"].values[:, ds["has_muscle"].values > 0]  # (n_times, n_oscillators) rad
    t0 = max(t[0], t[-1] - window)
    d = np.array([c[-1] - np.interp(t0, t, c) for c in th.T])
    return float(d.mean() / (2 * np.pi * (t[-1] - t0)))


def extension_section(
    doc: Report, specs: Sequence[RunSpec], results: dict, metrics: dict, figs: Path
) -> None:
    """Extension section: CPG with edge-cell feedback (docs/cpg.md)."""
    gains = [s for s in specs if s.group == "extension" and s.name in results]
    ent = [s for s in specs if s.group == "entrainment" and s.name in results]
    if not gains and not ent:
        return
    doc.h(2, "Extension: central pattern generator with edge-cell feedback")
    doc.p(
        "A chain of phase oscillators drives the muscles (docs/cpg.md). Without feedback it reproduces the control activation exactly; the feedback gain g (rad/s per unit strain) couples the sensed curvature back to the phases."
    )
    if gains:
        _gains(doc, gains, results, metrics, figs)
    if ent:
        _entrainment(doc, ent, results, figs)
    if gains:
        _perturbation(doc, figs)


def _gains(doc: Report, gains: list[RunSpec], results: dict, metrics: dict, figs: Path) -> None:
    """The swimming metrics at each feedback gain and the gain closest to the lamprey's lags."""
    from ..viz import plotting

    rows = []
    for s in gains:
        m = metrics[s.name]
        rows.append(
            [
                s.label,
                f"{m['wave_speed_ratio']:.3f}",
                f"{m['activation_wave_speed']:.3f}",
                f"{m['swim_speed']:.3f}",
                f"{m['phase_lag_24']:.3f}",
                f"{m['phase_lag_76']:.3f}",
                f"{1e3 * m['work_net']:.4f}",
                f"{m['cpg_frequency']:.3f}",
            ]
        )
    doc.table(
        [
            "feedback",
            "ratio",
            "activation wave (BL/s)",
            "U (BL/s)",
            "lag 24 %",
            "lag 76 %",
            "W net (mJ)",
            "CPG f (Hz)",
        ],
        rows,
    )
    best = min(
        gains,
        key=lambda s: (
            (metrics[s.name]["phase_lag_24"] - 0.10) ** 2
            + (metrics[s.name]["phase_lag_76"] - 0.23) ** 2
        ),
    )
    doc.p(f"Closest to the lamprey lags (0.10 at 24 %, 0.23 at 76 %): {best.label}.")
    fig = plotting.plot_phase([results[s.name] for s in gains], labels=[s.label for s in gains])
    save_figure(
        doc,
        figs,
        fig,
        "ext_phase_lags",
        "Phase-lag profiles for a range of feedback gains, with the lamprey data. Look "
        "for the gain whose profile passes closest to the lamprey points.",
        "Phase lag against position for several CPG feedback gains.",
    )


def _entrainment(doc: Report, ent: list[RunSpec], results: dict, figs: Path) -> None:
    """The CPG's frequency under each (gain, forcing frequency); locked within 1 %."""
    from ..viz.reproduce import plot_entrainment

    gs = sorted({s.overrides["cpg.feedback_gain"] for s in ent})
    fs = sorted({s.overrides["cpg.forcing_frequency"] for s in ent})
    by_point = {
        (s.overrides["cpg.feedback_gain"], s.overrides["cpg.forcing_frequency"]): s for s in ent
    }
    rows = []
    locked: dict[float, list[float]] = {}
    for g in gs:
        row, locked[g] = [f"g = {g:g}"], []
        for f in fs:
            s = by_point.get((g, f))
            if s is None:
                row.append("–")
                continue
            fc = cpg_frequency(results[s.name])
            ok = abs(fc - f) < 0.01 * f
            row.append(f"{fc:.3f}{' (locked)' if ok else ''}")
            if ok:
                locked[g].append(f)
        rows.append(row)
    doc.table(["feedback gain"] + [f"forcing {f:g} Hz" for f in fs], rows)
    save_figure(
        doc,
        figs,
        plot_entrainment(locked),
        "ext_entrainment",
        "Entrainment range of the CPG (muscles disconnected, body bent sinusoidally) "
        "against feedback gain. Look for the range widening with the gain.",
        "Markers at the forcing frequencies where the CPG locks, one row per gain.",
    )


def _perturbation(doc: Report, figs: Path) -> None:
    """A lateral push at three gains (run with the other runs: runs/perturbation.json)."""
    from ..viz.reproduce import plot_perturbation
    from .perturbation import cached_perturbations

    doc.h(3, "Perturbation: a lateral push mid-swim")
    doc.p(
        "At t = 8 s the front quarter of the body gets an extra yaw rate of 3 rad/s. Recovery time: "
        "until every later cycle's tail amplitude is within 2 % of the unpushed continuation "
        "(runs/perturbation.json, computed with the other runs and reused while the "
        "configuration and the version are unchanged)."
    )
    runs = cached_perturbations(figs.parent / "runs" / "perturbation.json")
    rows = [
        [f"{r['gain']:+g}", f"{r['recovery_time_s']:.0f} s" if r["recovered"] else "not recovered"]
        for r in runs
    ]
    doc.table(["feedback gain", "recovery time"], rows)
    save_figure(
        doc,
        figs,
        plot_perturbation(runs),
        "ext_perturbation",
        "Recovery of the tail amplitude after a lateral push, with and without "
        "feedback. Look for how fast each curve returns to the grey 2 % band.",
        "Tail amplitude relative to the unpushed run against time for three gains.",
    )


def water_section(
    doc: Report, specs: Sequence[RunSpec], results: dict, metrics: dict, figs: Path
) -> None:
    """The water-inertia section: every experiment under the resistive and the combined
    (resistive + Lighthill reactive) fluid, the phase-lag figure and the answer (docs/fluid.md)."""
    from .fluid_study import KEYS, answer, figure, markdown_table

    pairs = [s for s in specs if s.group == "water" and s.name in metrics and s.label in metrics]
    if not pairs:
        return
    table = {
        s.label: {
            model: {k: metrics[name].get(k) for k in (*KEYS, "steady_reached")}
            for model, name in (("resistive", s.label), ("combined", s.name))
        }
        for s in pairs
    }
    doc.h(2, "Water inertia: resistive vs combined fluid (beyond the source)")
    doc.p(
        "The source names Taylor's resistive forces, which leave out the water's inertia, as its "
        "model's main shortcoming. `fluid.model = \"combined\"` adds Lighthill's reactive "
        "(added-mass) forces, C_a ρ_f π a² per unit length, as inertia in the equations of motion "
        "(docs/fluid.md, docs/model.md (R 1)–(R 9)); c_ζ is the control's, not recalibrated."
    )
    doc.p(markdown_table(table))
    doc.p(answer(table))
    if "control" in results and "combined_control" in results:
        figure(
            {"resistive": results["control"], "combined": results["combined_control"]},
            figs / "water_phase_lag.png",
        )
        doc.img(
            "figures/water_phase_lag.png",
            "Phase lag (activation onset to maximal convex curvature) along the body, control "
            "under the resistive and the combined fluid, with the lamprey's values. Look at "
            "whether the combined curve moves towards the lamprey's points.",
            "Phase lag against position for the two fluid models and the lamprey data.",
        )
