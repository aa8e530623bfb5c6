"""Where dopri5 rejects steps in a run, and what other first steps of a segment would cost:
``python benchmarks/dopri5_restarts.py [PRESET] [--t-end 5] [--set key=value ...]``.

An instrumented numpy copy of the compiled step loop (``numerics.dopri5.dopri5_steps`` as
``numerics.drive.dopri5_segments`` calls it: the same tableau, controller, segment ends and output
times; the rhs is the compiled one, called from Python) counts accepted and rejected steps, and
for each rejection whether it was the first step of a segment (a segment starts at every
activation switch and cycle boundary, spec §6) and whether some muscle's lengthening rate V
changed sign across the rejected step (the kink of the force–velocity law at V = 0, spec §5).
Then the same run with other first steps of a segment: ``h_last`` (the compiled driver's: the
last accepted step of the previous segment, often cut short to end on the break), ``half``
(half of it), ``min_hairer`` (the smaller of it and Hairer's starting step at the new segment,
one more rhs call) and ``hairer`` (Hairer's alone). Prints the rhs calls of each and the largest
relative difference of the final state from ``h_last`` (the variants change the step sequence:
their results differ within the tolerance, not bit for bit). Slow (a Python step loop: ≈ 10 s for
5 s of control at N = 21).
"""

from __future__ import annotations

import argparse
import collections

import numpy as np

from anguilliform import load_config
from anguilliform.driver.plan import make_plan
from anguilliform.model.muscle_drive import side_geometry
from anguilliform.model.swimmer import Swimmer
from anguilliform.numerics.control import DOPRI5
from anguilliform.numerics.dopri5 import initial_step
from anguilliform.numerics.tableaux import DORMAND_PRINCE

_C, _A, _B, _E, _ = (np.asarray(a) for a in DORMAND_PRINCE[:5])
MODES = ("h_last", "half", "min_hairer", "hairer")


def _muscle_rates(sw: Swimmer, y: np.ndarray) -> np.ndarray:
    """Lengthening rates V (m/s) of both sides' muscles at the active joints, state y."""
    st = sw.unpack(y[:, None])
    phi, om = st["phi"][:, 0], st["omega"][:, 0]
    psi, dpsi = np.diff(phi)[sw.active], np.diff(om)[sw.active]
    cfg = sw.config.muscle
    b = sw.b_joint[sw.active]
    w = b / 2.0 if cfg.arm == "half_width" else b
    ch, sh = np.cos(0.5 * psi), np.sin(0.5 * psi)
    geo = side_geometry.py_func
    return np.array(
        [geo(sw.h, w, ch, sh, dpsi, s, sw.muscle.L0, cfg.strain_scale)[1] for s in (0, 1)]
    )


def run(sw: Swimmer, mode: str) -> tuple[collections.Counter, np.ndarray]:
    """The instrumented run; returns the counts and the final state."""
    plan = make_plan(sw, None, False, 0.0, None)
    sim = sw.config.simulation
    rtol, atol = sim.rtol, plan.atol
    y, t = plan.y0.copy(), 0.0
    h = initial_step(sw.rhs_segment(plan.stims[0]), 0.0, y, rtol, atol)
    c: collections.Counter = collections.Counter()
    muscles = sw.muscle_driven and sw.n_act > 0
    for i, t1 in enumerate(plan.breaks):
        fun = sw.rhs_segment(plan.stims[i])
        if i > 0 and mode != "h_last":
            if mode == "half":
                h = 0.5 * h
            else:
                guess = initial_step(fun, t, y, rtol, atol)
                c["nfev"] += 1  # its second rhs call (the first is the segment's stage 0)
                h = guess if mode == "hairer" else min(h, guess)
        K = np.empty((7, y.size))
        first, k_seg = 0, 0
        while t < t1:
            h = min(h, sim.max_step)
            if t + h >= t1 or t1 - (t + h) < 1e-12 * max(1.0, abs(t1)):
                h = t1 - t
            rejected = False
            while True:
                for s in range(first, 7):
                    if s == 0:
                        ys, ts = y, t
                    elif s < 6:
                        ys, ts = y + h * (_A[s, :s] @ K[:s]), t + _C[s] * h
                    else:
                        ys = y + h * (_B[:6] @ K[:6])
                        y_new, ts = ys, t + h
                    K[s] = fun(ts, ys)
                    c["nfev"] += 1
                first = 1
                sc = atol + rtol * np.maximum(np.abs(y), np.abs(y_new))
                en = float(np.sqrt(np.mean((h * (_E @ K) / sc) ** 2)))
                if en < 1.0:
                    break
                c["rejected, first step of a segment" if k_seg == 0 else "rejected, later"] += 1
                if k_seg > 0 and t - plan.starts[i] < 0.1 * (t1 - plan.starts[i]):
                    c["  of these later: in the first tenth of the segment"] += 1
                if k_seg > 0 and muscles:
                    flip = np.any(
                        np.sign(_muscle_rates(sw, y)) != np.sign(_muscle_rates(sw, y_new))
                    )
                    c["  of these later: a muscle's V changes sign"] += bool(flip)
                h *= max(DOPRI5.min_factor, DOPRI5.safety * en**DOPRI5.exponent)
                rejected = True
            c["accepted"] += 1
            k_seg += 1
            t = t + h if t + h < t1 else t1
            y = y_new.copy()
            K[0] = K[6]
            fac = (
                DOPRI5.max_factor
                if en == 0
                else min(DOPRI5.max_factor, DOPRI5.safety * en**DOPRI5.exponent)
            )
            h_last, h = h, h * (min(1.0, fac) if rejected else fac)
        c["segments"] += 1
        h = h_last  # the compiled driver's next first step (the variants change it above)
    return c, y


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", nargs="?", default="control")
    ap.add_argument("--t-end", type=float, default=5.0)
    ap.add_argument("--set", action="append", default=[], help="key=value overrides")
    ap.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES)
    a = ap.parse_args()
    over = {"simulation.t_end": a.t_end, "simulation.stop": "t_end"}
    for kv in a.set:
        k, v = kv.split("=", 1)
        over[k] = float(v) if v.replace(".", "", 1).replace("e-", "", 1).isdigit() else v
    sw = Swimmer.from_config(load_config(a.preset, over))
    print(f"{a.preset}, N = {sw.n}, t_end {a.t_end:g} s, rtol {sw.config.simulation.rtol:g}")
    ref = None
    for mode in a.modes:
        c, y = run(sw, mode)
        ref = y if ref is None else ref
        dev = float(np.max(np.abs(y - ref) / (np.abs(ref) + 1e-3)))
        counts = ", ".join(f"{k} {v}" for k, v in c.items() if k != "nfev")
        print(f"{mode:11s} rhs calls {c['nfev']:6d}  ({counts}); final state vs h_last {dev:.1e}")


if __name__ == "__main__":
    main()
