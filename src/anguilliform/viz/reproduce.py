"""Figures of the reproduction report that are not of a single run: the mechanism sweeps, the
CPG's entrainment range and the recovery after a push."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_entrainment", "plot_mechanism", "plot_perturbation"]


def plot_entrainment(locked: dict[float, list[float]]) -> Figure:
    """Markers at the forcing frequencies (Hz) where the CPG locks, one row per feedback gain
    (rad/s per unit strain); ``locked``: {gain: [frequency, ...]}."""
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for g, fs in locked.items():
        ax.plot(fs, [g] * len(fs), "s", ms=8)
    ax.set_xlabel("forcing frequency (Hz)")
    ax.set_ylabel("feedback gain (rad/s per unit strain)")
    ax.set_title("entrainment: forcing frequencies at which the CPG locks", fontsize=9)
    fig.tight_layout()
    return fig


def plot_perturbation(runs: Sequence[dict[str, Any]]) -> Figure:
    """Tail amplitude relative to the unpushed continuation against the end of each cycle (s),
    one curve per feedback gain, the 2 % recovery band shaded; ``runs`` from
    :func:`anguilliform.experiments.perturbation.perturbation`."""
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for r in runs:
        ax.plot(
            r["cycle_end"],
            r["tail_amplitude"] / r["tail_amplitude_unpushed"],
            "-o",
            ms=3,
            label=f"g = {r['gain']:+g}",
        )
    ax.axhspan(0.98, 1.02, color="0.9")
    ax.set_xlabel("end of cycle (s)")
    ax.set_ylabel("tail amplitude / unpushed")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_mechanism(sweeps: Sequence[dict[str, Any]], work: dict[str, dict[str, Any]]) -> Figure:
    """Three panels: the wave-speed ratio against damping and against taper (model with its
    analysis range, published values), and the muscle work per cycle (mJ) of the runs in
    ``work`` ({run: {"positive", "negative", "net"}} in J).

    Each of ``sweeps`` has ``x``, ``ratio``, ``lo``, ``hi`` (arrays), ``base`` (the control's
    value), ``published_zero`` (the published ratio without the ingredient), ``name`` and
    ``xlabel``."""
    fig = Figure(figsize=(13, 3.8))
    axes = fig.subplots(1, 3)
    for ax, s in zip(axes[:2], sweeps, strict=True):
        ax.fill_between(s["x"], s["lo"], s["hi"], color="0.85", label="analysis range")
        ax.plot(s["x"], s["ratio"], "o-", label="model (default analysis)")
        ax.plot([0.0], [s["published_zero"]], "ks", label=f"published without {s['name']}")
        ax.plot([s["base"]], [0.78], "k^", label="published control")
        ax.set_xlabel(s["xlabel"])
        ax.set_ylabel("wave-speed ratio")
        ax.legend(fontsize=7)
    ax = axes[2]
    names = list(work)
    xs = np.arange(len(names))
    ax.bar(xs - 0.2, [1e3 * work[n]["positive"] for n in names], 0.4, label="positive")
    ax.bar(xs - 0.2, [1e3 * work[n]["negative"] for n in names], 0.4, label="negative")
    ax.bar(xs + 0.2, [1e3 * work[n]["net"] for n in names], 0.4, label="net")
    ax.set_xticks(xs, names, rotation=20, fontsize=8)
    ax.set_ylabel("muscle work per cycle, all muscles (mJ)")
    ax.axhline(0, color="k", lw=0.5)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
