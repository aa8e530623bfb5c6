"""Where the step is rejected and how small the accepted steps are, relative to the stimulus
switches and to the kinks of the force-velocity law (not part of the test run):
`python benchmarks/kink_steps.py [PRESET] [N] [--method ark4|dopri5] [--t-end 3] [--set k=v ...]`.

Runs the preset through ``simulate`` with an instrumented copy of ark4's or dopri5's step loop
(the package's file, patched as benchmarks/_ark_copy.py does; one segment per call, the
per-segment loop, whose results are those of the batched one). For every step attempt it logs
t, h, the error norm, whether it was accepted and, for every muscle, the branch of α(v_c) of
spec §5 (0: α = 0 clamp, 1: shortening, 2: lengthening, 3: α_max clamp; :func:`solve_pdot`) at
the step's start and at its end (the candidate y_{n+1}): a branch that differs means that the
step straddles a kink of the force-velocity law (at v_c = 0 between 1 and 2, where dα/dv_c jumps
from α_m to α_p, or at a clamp), weighted by the muscle's λ Caf (the kink's size: Ṗ's jump in
slope is k5 P0 λ Caf (α_p - α_m)). Prints what the rejections and the small steps coincide
with: the first attempts after a stimulus switch, steps that straddle a kink, and the rest.
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import tempfile
import tomllib
from pathlib import Path

import numpy as np

import anguilliform
from anguilliform import load_config, simulate
from anguilliform.driver import loop as SIM

_ANCHOR = "            en = rms_norm(err, y, y_new, rtol, atol)\n"
_PROBE = """            if n_log[0] < log.shape[0] and mp_on:
                row = n_log[0]
                _branches(y, p, b0, a0)
                _branches(y_new, p, b1, a1)
                nf, nc, amp, imax, bb = 0, 0, 0.0, -1, -1
                for i in range(b0.shape[0]):
                    if b0[i] != b1[i]:
                        nf += 1
                        if b0[i] == 0 or b0[i] == 3 or b1[i] == 0 or b1[i] == 3:
                            nc += 1
                        if max(a0[i], a1[i]) > amp:
                            amp = max(a0[i], a1[i])
                            imax = i
                            bb = 4 * b0[i] + b1[i]
                log[row, 0] = t
                log[row, 1] = h
                log[row, 2] = en
                log[row, 3] = 1.0 if en <= 1.0 else 0.0
                log[row, 4] = t0
                log[row, 5] = nf
                log[row, 6] = nc
                log[row, 7] = amp
                log[row, 8] = imax
                log[row, 9] = bb
                n_log[0] += 1
"""
_SETUP = """    b0 = np.zeros(2 * p.terms.muscles.act.shape[0], np.int64)
    b1 = b0.copy()
    a0 = np.zeros(b0.shape[0])
    a1 = a0.copy()
    mp_on = p.terms.muscles.on
"""
_HELPER = '''
from anguilliform.model.muscle import solve_pdot
from anguilliform.model.muscle_drive import side_geometry


@njit(error_model="numpy")
def _branches(y, p, br, amp):
    """Branch of alpha(v_c) (solve_pdot's code) and lambda Caf of every muscle at the state y."""
    mp = p.terms.muscles
    n = p.chain.n
    iphi, _, _, iom, _ = mechanics_offsets(n)
    h = p.chain.h
    par = mp.mpar
    nact = mp.act.shape[0]
    nm = 2 * nact
    mu = par[0]
    for k in range(nact):
        j = mp.act[k]
        psi = y[iphi + j + 1] - y[iphi + j]
        dpsi = y[iom + j + 1] - y[iom + j]
        ch, sh = np.cos(0.5 * psi), np.sin(0.5 * psi)
        for side in range(2):
            L, V = side_geometry(h, mp.w[k], ch, sh, dpsi, side, mp.L0, mp.scale)
            i = side * nact + k
            caf = y[mp.off + nm + i]
            P = y[mp.off + 2 * nm + i]
            lc = L - par[1] - P / mu
            lam = min(max(1.0 + par[3] * (lc - par[2]) ** 2, 0.0), 1.0)
            _, b = solve_pdot(par[11] * par[12] * lam * caf, par[11] * P, V, mu, par[4], par[5],
                              par[6])
            br[i] = b
            amp[i] = lam * caf
'''


def probe(method: str):
    """The step loop of ``method`` (ark4 or dopri5) with two more arguments, log (rows, 10) and
    n_log (1,) int64, compiled from a patched copy of the package's file."""
    fname = {"ark4": "ark.py", "dopri5": "dopri5.py"}[method]
    src = (Path(anguilliform.__file__).parent / "numerics" / fname).read_text()
    sig = f"def {method}_steps(t0, t1, y0, t_eval, opts, p):\n"
    head = f'@njit(inline="always", error_model="numpy")\n{sig}'
    body_start = (
        '    """:func:`'
        + method
        + '` without its unused ``work`` argument (the same returns)."""\n'
    )
    for anchor in (_ANCHOR, head, body_start):
        if anchor not in src:
            raise SystemExit(f"numerics/{fname} changed: update benchmarks/kink_steps.py")
    src = src.replace(_ANCHOR, _ANCHOR + _PROBE)
    src = src.replace(head, '@njit(error_model="numpy")\n'
                      f"def {method}_steps(t0, t1, y0, t_eval, opts, p, log, n_log):\n")  # fmt: skip
    src = src.replace(body_start, body_start + _SETUP)
    if "mechanics_offsets" not in src:
        src = src.replace("from ..model.rhs import", "from ..model.state import mechanics_offsets\n"
                          "from ..model.rhs import")  # fmt: skip
    src += _HELPER
    for rel, absolute in (("from ..model.", "from anguilliform.model."),
                          ("from .", "from anguilliform.numerics.")):  # fmt: skip
        src = src.replace(rel, absolute)
    src = src.replace("cache=True", "cache=False")
    path = Path(tempfile.mkdtemp()) / f"{method}_kinkprobe.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return getattr(mod, f"{method}_steps")


def run(preset: str, n: int, method: str, t_end: float, sets: list[str]):
    """The log (attempts, 10) of one run and its result."""
    over = {"simulation.n_links": n, "simulation.t_end": t_end, "simulation.stop": "t_end",
            "simulation.method": method}  # fmt: skip
    for item in sets:
        key, value = item.split("=", 1)
        over[key] = tomllib.loads(f"v = {value}")["v"]
    cfg = load_config(preset, over)
    steps = probe(method)
    log = np.zeros((1_000_000, 10))
    n_log = np.zeros(1, np.int64)

    def stepper(t0, t1, y0, t_eval, opts, work, p):
        return steps(t0, t1, y0, t_eval, opts, p, log, n_log)

    import anguilliform.numerics.integrate as integrate

    setattr(integrate, method, stepper)
    SIM._BATCHED = ()
    res = simulate(cfg)
    return log[: n_log[0]], res, cfg


def summarise(log: np.ndarray, label: str, t_skip: float) -> dict:
    """Counts of attempts and rejections by what they coincide with, and the accepted steps."""
    log = log[log[:, 0] >= t_skip]
    t, h, _, acc, t0, nf, nc, amp, _, bb = log.T
    seg = np.unique(t0)
    # attempts of each call, in order; the first accepted step of a call and what precedes it
    first_call = np.r_[True, t0[1:] != t0[:-1]]
    idx_in_call = np.zeros(len(t), int)
    for i in range(1, len(t)):
        idx_in_call[i] = 0 if first_call[i] else idx_in_call[i - 1] + 1
    # accepted-step index within the call (0: the first accepted step)
    acc_in_call = np.zeros(len(t), int)
    c = 0
    for i in range(len(t)):
        if first_call[i]:
            c = 0
        acc_in_call[i] = c
        if acc[i]:
            c += 1
    at_switch = acc_in_call == 0  # attempts until the first accepted step after a switch
    early = (acc_in_call >= 1) & (acc_in_call <= 3)
    kink = nf > 0
    strong = kink & (amp > 0.05)
    rej = acc == 0
    out = {
        "label": label, "attempts": len(t), "rejected": int(rej.sum()),
        "segments": len(seg),
    }  # fmt: skip
    print(f"\n{label}: {len(t)} attempts, {rej.sum()} rejected ({100 * rej.mean():.1f} %), "
          f"{len(seg)} calls (segments), from t = {t_skip:g} s")  # fmt: skip
    cats = [
        ("first step(s) after a switch", at_switch),
        ("2nd-4th accepted step after a switch", early & ~at_switch),
        ("later, straddling a kink (lambda Caf > 0.05)", ~at_switch & ~early & strong),
        (
            "later, straddling a weak kink (lambda Caf <= 0.05)",
            ~at_switch & ~early & kink & ~strong,
        ),
        ("later, no kink", ~at_switch & ~early & ~kink),
    ]
    print(f"  {'attempts that are':52s} {'attempts':>9s} {'rejected':>9s} {'share of rej.':>13s}")
    for name, m in cats:
        print(f"  {name:52s} {m.sum():9d} {(m & rej).sum():9d} "
              f"{100 * (m & rej).sum() / max(1, rej.sum()):12.1f} %")  # fmt: skip
        out[name] = (int(m.sum()), int((m & rej).sum()))
    a = acc == 1
    # accepted steps straddling a strong kink against their neighbours
    ha = h[a]
    ka = strong[a]
    print(f"  accepted steps: median h {np.median(ha):.3g} s; straddling a kink: {ka.sum()} "
          f"({100 * ka.mean():.1f} %), median h {np.median(ha[ka]) if ka.any() else np.nan:.3g} s; "
          f"kink crossings with a clamp: {int((nc[a] > 0).sum())}")  # fmt: skip
    # does a strong kink inside a step make it fail? (the share among rejected and accepted)
    vc0 = strong & np.isin(bb, (4 * 1 + 2, 4 * 2 + 1))  # the kink at v_c = 0 (branches 1, 2)
    for name, m in (("rejected", rej), ("accepted", a)):
        print(f"  {name} attempts straddling a kink with lambda Caf > 0.05: "
              f"{100 * (m & strong).sum() / max(1, m.sum()):.1f} % (at v_c = 0: "
              f"{100 * (m & vc0).sum() / max(1, m.sum()):.1f} %; lambda Caf > 0.5: "
              f"{100 * (m & (amp > 0.5)).sum() / max(1, m.sum()):.1f} %)")  # fmt: skip
    # step size against time since the switch
    since = t - t0
    bins = [0, 0.5e-3, 1e-3, 2e-3, 4e-3, 8e-3, 1.0]
    print("  time since the switch (ms): median accepted h (ms), attempts, rejected")
    for lo, hi in itertools.pairwise(bins):
        m = a & (since >= lo) & (since < hi)
        mm = (since >= lo) & (since < hi)
        if mm.any():
            print(f"    [{lo * 1e3:4.1f}, {hi * 1e3:6.1f}): h {np.median(h[m]) * 1e3 if m.any() else np.nan:.3f}, "
                  f"{mm.sum()} attempts, {(mm & rej).sum()} rejected")  # fmt: skip
    # switch spacing
    if len(seg) > 1:
        print(f"  median segment length {np.median(np.diff(seg)) * 1e3:.2f} ms, "
              f"accepted steps per segment {a.sum() / len(seg):.1f}")  # fmt: skip
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", nargs="?", default="control")
    ap.add_argument("n", nargs="?", type=int, default=100)
    ap.add_argument("--method", default="ark4", choices=["ark4", "dopri5"])
    ap.add_argument("--t-end", type=float, default=3.0)
    ap.add_argument("--t-skip", type=float, default=1.0, help="ignore attempts before (s)")
    ap.add_argument("--set", action="append", default=[], help="key=value (TOML value)")
    ap.add_argument("--save", help="write the log (.npy)")
    ap.add_argument("--load", help="summarise a log written by --save instead of running")
    a = ap.parse_args()
    if a.load:
        summarise(np.load(a.load), a.load, a.t_skip)
        return
    log, res, _ = run(a.preset, a.n, a.method, a.t_end, a.set)
    if a.save:
        np.save(a.save, log)
    label = (f"{a.preset}, N = {a.n}, {a.method}, rtol {res.dataset.attrs['rtol']:g}, "
             f"{a.t_end:g} s, nfev {res.dataset.attrs['nfev']}")  # fmt: skip
    summarise(log, label, a.t_skip)


if __name__ == "__main__":
    main()
