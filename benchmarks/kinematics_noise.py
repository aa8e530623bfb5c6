"""The noise-recovery table of docs/kinematics.md: a model run's midline, degraded as a tracked
video would be, analysed by ``anguilliform kinematics analyse``'s code, against the run's own
metrics.

    PYTHONPATH=src python benchmarks/kinematics_noise.py [--seeds 10]

The run: the ``prescribed`` preset, N = 21, t_end = 6 s, output every 0.02 s. Degradation
(:func:`degrade`): Gaussian noise of ``sigma`` body lengths on every coordinate, a fraction of
frames dropped at random, the lengths in pixels (scale unknown to the analysis), the image
rotated and translated. The analysis is told neither the frequency nor the noise (GCV).
"""

from __future__ import annotations

import argparse

import numpy as np

from anguilliform import load_config, simulate
from anguilliform.analysis.kinematics import analyse_midline
from anguilliform.analysis.midline import MidlineTable, midline_table, model_midline

RUN = {"simulation.t_end": 6.0, "simulation.output_interval": 0.02}


def degrade(
    table: MidlineTable,
    length: float,
    *,
    sigma: float,
    drop: float,
    seed: int,
    pixels_per_metre: float = 3217.0,
    angle: float = 0.7,
    shift: tuple[float, float] = (412.0, -96.0),
) -> MidlineTable:
    """The midline as a tracker would give it: rotated by ``angle`` (rad), in pixels, shifted,
    ``sigma`` BL of noise per coordinate, a fraction ``drop`` of the frames removed (never the
    last: the analysed cycle ends there in both analyses). No arclength column."""
    rng = np.random.default_rng(seed)
    c, s = np.cos(angle), np.sin(angle)
    x = pixels_per_metre * (c * table.x - s * table.y) + shift[0]
    y = pixels_per_metre * (s * table.x + c * table.y) + shift[1]
    noise = sigma * length * pixels_per_metre
    x = x + noise * rng.standard_normal(x.size)
    y = y + noise * rng.standard_normal(y.size)
    times = np.unique(table.time)
    dropped = rng.random(times.size) < drop
    dropped[-1] = False
    keep = ~np.isin(table.time, times[dropped])
    return MidlineTable(table.time[keep], x[keep], y[keep])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    res = simulate(load_config("prescribed", RUN))
    m = res.metrics()
    table = midline_table(model_midline(res.dataset, res.config))
    length = res.config.body.length
    print(f"model: c = {m['curvature_wave_speed']:.4f} BL/s, tail = {m['tail_amplitude']:.4f} BL")
    print(
        "| noise (BL) | drops | c error: mean ± sd (max) % | tail amp. error: mean ± sd (max) % |"
    )
    print("|---|---|---|---|")
    for sigma, drop in ((0.0, 0.0), (0.001, 0.05), (0.002, 0.05), (0.005, 0.05), (0.01, 0.05)):
        ec, ea = [], []
        for seed in range(args.seeds):
            a = analyse_midline(degrade(table, length, sigma=sigma, drop=drop, seed=seed))
            ec.append(100 * (a["curvature_wave_speed"] / m["curvature_wave_speed"] - 1))
            ea.append(100 * (a["tail_amplitude"] / m["tail_amplitude"] - 1))
        cells = [f"{np.mean(e):+.2f} ± {np.std(e):.2f} ({np.max(np.abs(e)):.2f})" for e in (ec, ea)]
        print(f"| {sigma:g} | {drop:.0%} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    main()
