"""What limits ark4's step size (not part of the test run):
`python benchmarks/step_budget.py [PRESET] [N] [--t-end 3] [--set key=value ...]`.

Builds an instrumented copy of ``numerics/ark.py``'s ``ark4`` (the same step loop; it also adds,
for every attempted step, each state entry's share (err_i / sc_i)^2 / n of the squared error norm
and counts attempts and rejections) and runs the preset through ``simulate`` with it, one segment
per call (the per-segment loop, whose results are those of the batched one). Prints steps per
simulated second, the rejections, the share of the error norm by state block and the entries
that carry most of it: the state entries whose accuracy sets the step.
"""

from __future__ import annotations

import argparse

import numpy as np

from _ark_copy import patched
from anguilliform import load_config, simulate
from anguilliform.driver import loop as SIM  # the integration loop: which methods run batched
from anguilliform.model import Swimmer

_ANCHOR = "            en = rms_norm(err, y, y_new, rtol, atol)\n"
_PROBE = """            stats[0] += 1
            if en > 1.0:
                stats[1] += 1
            for i in range(n_s):
                sc = atol[i] + rtol * max(abs(y[i]), abs(y_new[i]))
                acc[i] += (err[i] / sc) ** 2 / n_s
"""


def instrumented_ark4():
    """ark4's step loop with two more arguments, acc (n_state,) and stats (2,), compiled from a
    copy of its source (the package's file, so the copy follows any change to it)."""
    sig = (
        '@njit(inline="always", error_model="numpy")\ndef ark4_steps(t0, t1, y0, t_eval, opts, p):'
    )
    probe_sig = (
        '@njit(error_model="numpy")\ndef ark4_steps(t0, t1, y0, t_eval, opts, p, acc, stats):'
    )
    return patched([(_ANCHOR, _ANCHOR + _PROBE), (sig, probe_sig)], "ark_probe",
                   "step_budget.py").ark4_steps  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", nargs="?", default="control")
    ap.add_argument("n", nargs="?", type=int, default=100)
    ap.add_argument("--t-end", type=float, default=3.0)
    ap.add_argument("--set", action="append", default=[], help="key=value (TOML value)")
    ap.add_argument("--top", type=int, default=8)
    a = ap.parse_args()
    import tomllib

    over = {"simulation.n_links": a.n, "simulation.t_end": a.t_end, "simulation.stop": "t_end",
            "simulation.method": "ark4"}  # fmt: skip
    for item in a.set:
        key, value = item.split("=", 1)
        over[key] = tomllib.loads(f"v = {value}")["v"]
    cfg = load_config(a.preset, over)
    sw = Swimmer.from_config(cfg)
    acc, stats = np.zeros(sw.n_state), np.zeros(2)
    probe = instrumented_ark4()

    def ark4(t0, t1, y0, t_eval, opts, work, p):
        return probe(t0, t1, y0, t_eval, opts, p, acc, stats)

    import anguilliform.numerics.integrate as integrate

    integrate.ark4 = ark4  # read by _segments.segment_implicit at each call
    SIM._BATCHED = ("dopri5",)  # ark4 one segment per call, through the probe
    res = simulate(cfg)
    attempts, rejected = stats
    print(f"{a.preset}, N = {a.n}, {a.t_end:g} s, {' '.join(a.set) or 'defaults'}: "
          f"{attempts / a.t_end:.0f} step attempts per simulated second, "
          f"{100 * rejected / attempts:.0f} % rejected, {res.dataset.attrs['nfev']} rhs calls, "
          f"swim speed {res.metrics()['swim_speed']:.6g} BL/s")  # fmt: skip
    lay, total = sw.layout, acc.sum()
    blocks = ["x1", "y1", "phi", "vx1", "vy1", "omega"]
    if sw.n_act:
        blocks += ["calcium_free", "calcium_bound", "stress"]
    print("share of the squared error norm by block: " + ", ".join(
        f"{b} {acc[lay.block(b)].sum() / total:.3f}" for b in blocks))  # fmt: skip
    labels = lay.labels()
    print("largest entries: " + ", ".join(
        f"{labels[i]} {acc[i] / total:.3f}" for i in np.argsort(acc)[::-1][: a.top]))  # fmt: skip


if __name__ == "__main__":
    main()
