"""Three integrator changes to ark4, measured and not kept (not part of the test run):
`python benchmarks/ark_variants.py [--presets prescribed control] [--n 100] [--t-end 3]
[--rtols 1e-7 3e-7 1e-6 3e-6 1e-5] [--variants ark4 filtered ark3 ark5]`; with `--pieces
[--rounds 3]`, the cost of one rhs call, banded solve and factorisation inside runs instead.

Work against accuracy (docs/performance.md, "Three integrator changes, measured and not kept").
Builds patched copies of ``numerics/ark.py`` (as benchmarks/step_budget.py does, from the
package's own file, so the copies follow any change to it):

- ``ark4``: the package's ARK4(3)6L[2]SA, unchanged (the copy is compiled like the variants);
- ``filtered``: the same pair, its embedded error estimate filtered through (I - h gamma T)^{-1}
  before the norm is taken (Hairer & Wanner, Solving ODEs II, IV.8; Shampine 1980): one more
  banded solve per attempt, the stiff components' estimate damped;
- ``ark5``: ARK5(4)8L[2]SA (Kennedy & Carpenter 2003, Appl. Numer. Math. 44:139-181), 8 stages,
  7 implicit, the controller exponent 1/5; ``ark3``: ARK3(2)4L[2]SA (the same paper), 4 stages,
  3 implicit, exponent 1/3; the tables are checked against the order conditions before anything
  runs (a subset of the order conditions, see ``check``);
- with ``--pieces``: ``rhs2``, ``solve2``, ``factor2``, ark4 doing one piece twice (timing only).

Each variant runs the preset at each rtol (atol = 1e-3 rtol), one segment per call through
``simulate``; printed are the rhs calls and the error against a reference run of the package's
ark4 at rtol 1e-10, atol 1e-13: the largest |phi - phi_ref| over all samples and links, relative
to the range of phi_ref, and the relative deviation of the swim speed.
"""

from __future__ import annotations

import argparse
from fractions import Fraction as Fr
from typing import NamedTuple

import numpy as np

from _ark_copy import ark_source, compile_copy
from anguilliform import load_config, simulate
from anguilliform.driver import loop as SIM  # the integration loop: which methods run batched


def _q(a: int, b: int) -> Fr:
    return Fr(a, b)


class Pair(NamedTuple):
    """An ARK pair as rationals: s stages, order p (weights b) and embedded order p - 1 (b_hat),
    the ESDIRK diagonal gamma, abscissae c, the explicit table ae and the implicit table's strictly
    lower part ai ({(i, j): a_ij})."""

    name: str
    p: int
    gamma: Fr
    c: list[Fr]
    ae: dict[tuple[int, int], Fr]
    ai: dict[tuple[int, int], Fr]
    b: list[Fr]
    bh: list[Fr]


# Kennedy & Carpenter (2003), Appl. Numer. Math. 44:139-181; the same rationals as SUNDIALS
# ARKODE's tables ARK324L2SA_{ERK,DIRK}_4_2_3 and ARK548L2SA_{ERK,DIRK}_8_4_5.
_G3 = _q(1767732205903, 4055673282236)
ARK3 = Pair(
    "ARK3(2)4L[2]SA", 3, _G3,
    [Fr(0), _q(1767732205903, 2027836641118), _q(3, 5), Fr(1)],
    {(1, 0): _q(1767732205903, 2027836641118),
     (2, 0): _q(5535828885825, 10492691773637), (2, 1): _q(788022342437, 10882634858940),
     (3, 0): _q(6485989280629, 16251701735622), (3, 1): _q(-4246266847089, 9704473918619),
     (3, 2): _q(10755448449292, 10357097424841)},
    {(1, 0): _G3,
     (2, 0): _q(2746238789719, 10658868560708), (2, 1): _q(-640167445237, 6845629431997),
     (3, 0): _q(1471266399579, 7840856788654), (3, 1): _q(-4482444167858, 7529755066697),
     (3, 2): _q(11266239266428, 11593286722821)},
    [_q(1471266399579, 7840856788654), _q(-4482444167858, 7529755066697),
     _q(11266239266428, 11593286722821), _G3],
    [_q(2756255671327, 12835298489170), _q(-10771552573575, 22201958757719),
     _q(9247589265047, 10645013368117), _q(2193209047091, 5459859503100)],
)  # fmt: skip
ARK5 = Pair(
    "ARK5(4)8L[2]SA", 5, _q(41, 200),
    [Fr(0), _q(41, 100), _q(2935347310677, 11292855782101), _q(1426016391358, 7196633302097),
     _q(92, 100), _q(24, 100), _q(3, 5), Fr(1)],
    {(1, 0): _q(41, 100),
     (2, 0): _q(367902744464, 2072280473677), (2, 1): _q(677623207551, 8224143866563),
     (3, 0): _q(1268023523408, 10340822734521), (3, 2): _q(1029933939417, 13636558850479),
     (4, 0): _q(14463281900351, 6315353703477), (4, 2): _q(66114435211212, 5879490589093),
     (4, 3): _q(-54053170152839, 4284798021562),
     (5, 0): _q(14090043504691, 34967701212078), (5, 2): _q(15191511035443, 11219624916014),
     (5, 3): _q(-18461159152457, 12425892160975), (5, 4): _q(-281667163811, 9011619295870),
     (6, 0): _q(19230459214898, 13134317526959), (6, 2): _q(21275331358303, 2942455364971),
     (6, 3): _q(-38145345988419, 4862620318723), (6, 4): _q(-1, 8), (6, 5): _q(-1, 8),
     (7, 0): _q(-19977161125411, 11928030595625), (7, 2): _q(-40795976796054, 6384907823539),
     (7, 3): _q(177454434618887, 12078138498510), (7, 4): _q(782672205425, 8267701900261),
     (7, 5): _q(-69563011059811, 9646580694205), (7, 6): _q(7356628210526, 4942186776405)},
    {(1, 0): _q(41, 200),
     (2, 0): _q(41, 400), (2, 1): _q(-567603406766, 11931857230679),
     (3, 0): _q(683785636431, 9252920307686), (3, 2): _q(-110385047103, 1367015193373),
     (4, 0): _q(3016520224154, 10081342136671), (4, 2): _q(30586259806659, 12414158314087),
     (4, 3): _q(-22760509404356, 11113319521817),
     (5, 0): _q(218866479029, 1489978393911), (5, 2): _q(638256894668, 5436446318841),
     (5, 3): _q(-1179710474555, 5321154724896), (5, 4): _q(-60928119172, 8023461067671),
     (6, 0): _q(1020004230633, 5715676835656), (6, 2): _q(25762820946817, 25263940353407),
     (6, 3): _q(-2161375909145, 9755907335909), (6, 4): _q(-211217309593, 5846859502534),
     (6, 5): _q(-4269925059573, 7827059040749),
     (7, 0): _q(-872700587467, 9133579230613), (7, 3): _q(22348218063261, 9555858737531),
     (7, 4): _q(-1143369518992, 8141816002931), (7, 5): _q(-39379526789629, 19018526304540),
     (7, 6): _q(32727382324388, 42900044865799)},
    [_q(-872700587467, 9133579230613), Fr(0), Fr(0), _q(22348218063261, 9555858737531),
     _q(-1143369518992, 8141816002931), _q(-39379526789629, 19018526304540),
     _q(32727382324388, 42900044865799), _q(41, 200)],
    [_q(-975461918565, 9796059967033), Fr(0), Fr(0), _q(78070527104295, 32432590147079),
     _q(-548382580838, 3424219808633), _q(-33438840321285, 15594753105479),
     _q(3629800801594, 4656183773603), _q(4035322873751, 18575991585200)],
)  # fmt: skip
PAIRS = {"ark3": ARK3, "ark5": ARK5}


def _full(pair: Pair, lower: dict, diag: Fr = Fr(0)) -> list[list[Fr]]:
    s = len(pair.c)
    a = [[Fr(0)] * s for _ in range(s)]
    for (i, j), v in lower.items():
        a[i][j] = v
    for i in range(1, s):
        a[i][i] = diag
    return a


def check(pair: Pair) -> None:
    """Row sums = c; for both tables, with b up to order min(p, 4) and with b_hat up to p - 1: the
    conditions of orders 1-3 and two of order 4 (b c^3 = 1/4, b c A c = 1/8); and b c^(p-1) = 1/p.
    In rational arithmetic, before anything runs: a transcription error of one entry fails here
    (not a full check of every order-4/5 and coupling condition)."""
    c, s = pair.c, len(pair.c)
    for a in (_full(pair, pair.ae), _full(pair, pair.ai, pair.gamma)):
        # the published rationals meet the conditions to ~1e-26, not exactly
        assert all(abs(float(sum(a[i]) - c[i])) < 1e-14 for i in range(s)), "row sums are not c"
        ac = [sum(a[i][j] * c[j] for j in range(s)) for i in range(s)]
        for w, order in ((pair.b, min(pair.p, 4)), (pair.bh, pair.p - 1)):
            conds = {
                1: [(sum(w), Fr(1))],
                2: [(sum(w[i] * c[i] for i in range(s)), _q(1, 2))],
                3: [(sum(w[i] * c[i] ** 2 for i in range(s)), _q(1, 3)),
                    (sum(w[i] * ac[i] for i in range(s)), _q(1, 6))],
                4: [(sum(w[i] * c[i] ** 3 for i in range(s)), _q(1, 4)),
                    (sum(w[i] * c[i] * ac[i] for i in range(s)), _q(1, 8))],
            }  # fmt: skip
            for k in range(1, order + 1):
                for got, want in conds[k]:
                    assert abs(float(got - want)) < 1e-14, (pair.name, k, float(got), float(want))
    bushy = sum(pair.b[i] * c[i] ** (pair.p - 1) for i in range(s))
    assert abs(float(bushy - _q(1, pair.p))) < 1e-14, (pair.name, float(bushy))


# --pieces: one piece of the step done twice (the second result unused), so that the extra run
# time over the extra calls is that piece's cost inside a run; rhs2 counts its extra calls in nfev
_ALLOC = "    FI = np.zeros((6, n_s))  # T (Y_i - y_n), the implicit part\n"
_RHS = "                F[s] = rhs_kernel(t + _C[s] * h, ys, p)\n"
_SOLVE = "                chain_solve(p, hg, coef, cj, ej, ab, xw, r, z)\n"
_FACTOR = (
    "            w_factor(t, y, p, hg, not rejected and since % _REFRESH == 0, ab, coef, cj, ej)\n"
)
_TWICE = {
    "rhs2": (_RHS, _RHS + "                FX[s] = rhs_kernel(t + _C[s] * h, ys, p)\n"
             "                nfev += 1\n"),
    "solve2": (_SOLVE, _SOLVE + "                chain_solve(p, hg, coef, cj, ej, ab, xw, r, zx)\n"),
    "factor2": (_FACTOR, _FACTOR + _FACTOR),
}  # fmt: skip
_TABLE_START = "_GAMMA, _C, _AE, _AI, _B, _BHAT = ARK436L2SA[:6]"
_TABLE_END = "_E = _B - _BHAT\n"
_NORM = "            en = rms_norm(err, y, y_new, rtol, atol)\n"
_FILTERED = (
    "            chain_solve(p, hg, coef, cj, ej, ab, xw, err, z)\n"
    "            en = rms_norm(z, y, y_new, rtol, atol)\n"
)


def _tables(pair: Pair) -> str:
    def arr(rows: list[list[Fr]]) -> str:
        return "np.array([" + ", ".join(
            "[" + ", ".join(f"{float(v)!r}" for v in r) + "]" for r in rows) + "])"  # fmt: skip

    def vec(v: list[Fr]) -> str:
        return "np.array([" + ", ".join(repr(float(x)) for x in v) + "])"

    return (
        f"_GAMMA = {float(pair.gamma)!r}\n_C = {vec(pair.c)}\n_AE = {arr(_full(pair, pair.ae))}\n"
        f"_AI = {arr(_full(pair, pair.ai))}\n_B = {vec(pair.b)}\n_BHAT = {vec(pair.bh)}\n"
        # the controller's exponent -1 / (embedded order + 1)
        f"_CTL = ARK4._replace(exponent=-{1 / pair.p!r})\n"
    )


def variant(name: str):
    """The ``ark4`` function of a patched, freshly compiled copy of numerics/ark.py."""
    anchors = [_NORM, _TABLE_START, _TABLE_END, "(6, n_s)", "range(1, 6)", "range(6)",
               ", ARK4)", _ALLOC, _RHS, _SOLVE, _FACTOR]  # fmt: skip
    src = ark_source(anchors, "ark_variants.py")
    if name == "filtered":
        src = src.replace(_NORM, _FILTERED)
    elif name in PAIRS:
        pair = PAIRS[name]
        st = len(pair.c)
        i, j = src.index(_TABLE_START), src.index(_TABLE_END)
        src = src[:i] + _tables(pair) + src[j:]
        src = src.replace("(6, n_s)", f"({st}, n_s)").replace("range(1, 6)", f"range(1, {st})")
        src = src.replace("range(6)", f"range({st})").replace(", ARK4)", ", _CTL)")
    elif name in _TWICE:
        old, new = _TWICE[name]
        src = src.replace(old, new).replace(
            _ALLOC, _ALLOC + "    FX = np.empty((6, n_s))\n    zx = np.empty(n_s)\n"
        )
    elif name != "ark4":
        raise SystemExit(f"unknown variant {name!r}: ark4, filtered, ark3, ark5")
    return compile_copy(src, f"ark_{name}").ark4


def pieces(presets: list[str], n: int, t_end: float, rounds: int) -> None:
    """Whole runs of the ark4 copy and of its three doubled variants, alternating ``rounds``
    times (best of 2 per round, then the median over rounds); the extra time over the extra calls.
    The attempts A come from rhs2's extra calls (5 A); the solves are 5 A, the factorisations A."""
    import statistics
    import time

    import anguilliform.numerics.integrate as integrate

    names = ["ark4", "rhs2", "solve2", "factor2"]
    fns = {v: variant(v) for v in names}
    SIM._BATCHED = ("dopri5",)
    for preset in presets:
        cfg = load_config(preset, {"simulation.n_links": n, "simulation.t_end": t_end,
                                   "simulation.stop": "t_end", "simulation.method": "ark4"})  # fmt: skip
        walls: dict[str, list[float]] = {v: [] for v in names}
        nfev = {}
        for v in names:  # warm-up: compilation
            integrate.ark4 = fns[v]
            nfev[v] = simulate(cfg).nfev
        for _ in range(rounds):
            for v in names:
                integrate.ark4 = fns[v]
                best = float("inf")
                for _ in range(2):
                    t0 = time.perf_counter()
                    simulate(cfg)
                    best = min(best, time.perf_counter() - t0)
                walls[v].append(best)
        med = {v: statistics.median(w) for v, w in walls.items()}
        attempts = (nfev["rhs2"] - nfev["ark4"]) / 5
        extra = {"rhs2": 5 * attempts, "solve2": 5 * attempts, "factor2": attempts}
        print(f"{preset}, N = {n}, {t_end:g} s: {nfev['ark4']} rhs calls, {attempts:.0f} step "
              f"attempts, whole run {med['ark4']:.3f} s ({1e6 * med['ark4'] / attempts:.0f} us "
              f"per attempt)")  # fmt: skip
        for v, what in (("rhs2", "rhs call"), ("solve2", "banded solve"),
                        ("factor2", "factorisation")):  # fmt: skip
            print(f"  one {what}: {1e6 * (med[v] - med['ark4']) / extra[v]:.1f} us")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--presets", nargs="+", default=["prescribed", "control"])
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--t-end", type=float, default=3.0)
    ap.add_argument("--rtols", nargs="+", type=float, default=[1e-7, 3e-7, 1e-6, 3e-6, 1e-5])
    ap.add_argument("--variants", nargs="+", default=["ark4", "filtered", "ark3", "ark5"])
    ap.add_argument("--pieces", action="store_true",
                    help="instead: the cost of one rhs call, solve and factorisation inside runs")  # fmt: skip
    ap.add_argument("--rounds", type=int, default=3, help="with --pieces: alternations")
    a = ap.parse_args()
    if a.pieces:
        pieces(a.presets, a.n, a.t_end, a.rounds)
        return
    for pair in PAIRS.values():
        check(pair)
    import anguilliform.numerics.integrate as integrate

    base = {"simulation.n_links": a.n, "simulation.t_end": a.t_end, "simulation.stop": "t_end",
            "simulation.method": "ark4"}  # fmt: skip
    package_ark4 = integrate.ark4
    fns = {v: variant(v) for v in a.variants}
    SIM._BATCHED = ("dopri5",)  # ark4 one segment per call, through integrate.ark4
    print(f"N = {a.n}, {a.t_end:g} s, atol = 1e-3 rtol; error of phi: max over samples and links "
          "/ range of the reference")  # fmt: skip
    for preset in a.presets:
        integrate.ark4 = package_ark4
        ref = simulate(load_config(preset, {**base, "simulation.rtol": 1e-10,
                                            "simulation.atol": 1e-13}))  # fmt: skip
        phi_ref = ref.dataset["phi"].values
        v_ref = ref.metrics()["swim_speed"]
        print(f"{preset}: reference {ref.nfev} rhs calls, swim speed {v_ref:.8g} BL/s")
        points: dict[str, list[tuple[int, float]]] = {}
        for name, fn in fns.items():
            integrate.ark4 = fn
            for rtol in a.rtols:
                over = {**base, "simulation.rtol": rtol, "simulation.atol": 1e-3 * rtol}
                r = simulate(load_config(preset, over))
                e = np.abs(r.dataset["phi"].values - phi_ref).max() / np.ptp(phi_ref)
                dv = abs(r.metrics()["swim_speed"] / v_ref - 1)
                points.setdefault(name, []).append((r.nfev, e))
                print(f"  {name:9s} rtol {rtol:.0e}: {r.nfev:7d} rhs calls, phi error {e:.2e}, "
                      f"swim speed {dv:.1e}", flush=True)  # fmt: skip
        if "ark4" in points:
            equal_error(points)


def equal_error(points: dict[str, list[tuple[int, float]]]) -> None:
    """Each variant's points against ark4 at the same phi error: ark4's rhs calls there, by
    log-log interpolation along ark4's front (its points that no cheaper ark4 point beats in
    error); '-' outside the errors ark4 reached. Rhs calls of different pairs are not the same
    cost: ark3's step is 4 rhs calls, 3 solves and 1 factorisation, ark4's 6, 5 and 1, ark5's 8, 7
    and 1 (docs/performance.md)."""
    front: list[tuple[int, float]] = []
    for calls, err in sorted(points["ark4"], key=lambda q: q[1]):
        if not front or calls < front[-1][0]:
            front.append((calls, err))
    le = np.log([f[1] for f in front])
    lc = np.log([f[0] for f in front])
    print("  at equal phi error: the variant's rhs calls / ark4's")
    for name, pts in points.items():
        if name == "ark4":
            continue
        cells = []
        for calls, err in pts:
            if le[0] <= np.log(err) <= le[-1]:
                cells.append(f"{calls / np.exp(np.interp(np.log(err), le, lc)):.2f}")
            else:
                cells.append("-")
        print(f"    {name:9s} " + " ".join(f"{c:>5s}" for c in cells), flush=True)


if __name__ == "__main__":
    main()
