"""Cycle by cycle, a coupled swimmer's chain of saved runs (a run from rest and its --restart
continuations, cfd_swimmer.py --save-dir): the mean speed over each whole cycle [k - 1, k] / f
(the centre of mass's displacement, interpolated at the cycle's ends, over the period; BL/s), its
heading (degrees), and the cycle-mean flow force along the swimming direction on the head, middle
and tail thirds of the links (uN; positive = thrust, along the swimming direction), from every
cycle both ends of which the chain's samples cover (docs/fluid.md, "Grid convergence of the
coupled swimmer", item 5).

    python benchmarks/cfd_cycles.py DIR/prescribed_trt_sc2_64.nc DIR/prescribed_trt_sc2_64_t2.nc \
        DIR/prescribed_trt_sc2_64_t5.nc DIR/prescribed_trt_sc2_64_t8.nc --json out.json
"""

import argparse
import json
import math

import numpy as np

from anguilliform.driver import open_result


def chain(paths: list[str]) -> dict[str, np.ndarray]:
    """The samples of the runs in time order (a continuation's first sample, the previous run's
    last, kept once): time (n_t,), com_x, com_y (n_t,), hydro_force_x/_y (n_t, N)."""
    keys = ("com_x", "com_y", "hydro_force_x", "hydro_force_y")
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("time", *keys)}
    t_last = -math.inf
    for p in paths:
        ds = open_result(p).dataset
        t = ds.time.values
        new = t > t_last + 1e-12
        parts["time"].append(t[new])
        for k in keys:
            parts[k].append(ds[k].values[new])
        t_last = float(t[-1])
    return {k: np.concatenate(v) for k, v in parts.items()}


def cycles(paths: list[str], frequency: float, length: float) -> list[dict]:
    """One row per whole cycle the chain covers; ``length`` the body's (m)."""
    c = chain(paths)
    t, period = c["time"], 1.0 / frequency
    n = c["hydro_force_x"].shape[1]
    thirds = (slice(0, n // 3), slice(n // 3, 2 * n // 3), slice(2 * n // 3, n))
    rows = []
    for k in range(1, int((t[-1] + 1e-9) / period) + 1):
        a, b = (k - 1) * period, k * period
        if a < t[0] - 1e-9:
            continue
        d = np.array([np.interp(b, t, c[q]) - np.interp(a, t, c[q]) for q in ("com_x", "com_y")])
        e = d / np.hypot(*d)
        w = (t >= a - 1e-9) & (t <= b + 1e-9)
        along = e[0] * c["hydro_force_x"][w] + e[1] * c["hydro_force_y"][w]  # (n_w, N) N
        f = np.trapezoid(along, t[w], axis=0) / (t[w][-1] - t[w][0])
        thrust = [float(1e6 * f[s].sum()) for s in thirds]
        rows.append({
            "cycle_end_s": b,
            "speed": float(np.hypot(*d) / period / length),
            "heading_deg": float(math.degrees(math.atan2(d[1], d[0]))),
            "thrust_head_mid_tail_uN": thrust,
        })  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", help="the chain's result files, in time order")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    cfg = open_result(a.files[0]).config
    rows = cycles(a.files, cfg.frequency, cfg.body.length)
    for r in rows:
        h, m, t = r["thrust_head_mid_tail_uN"]
        print(f"cycle to {r['cycle_end_s']:g} s: {r['speed']:.5f} BL/s, heading "
              f"{r['heading_deg']:.1f} deg, thrust head {h:.1f} mid {m:.1f} tail {t:.1f} uN")  # fmt: skip
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"files": a.files, "cycles": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
