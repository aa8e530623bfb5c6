"""The error budget behind the default tolerance (issue 25; not part of the test run):
`python benchmarks/error_budget.py [--presets ...] [--n 21 100] [--out PATH]`.

For every preset and N, one converged run (rtol 1e-10, atol 1e-13) and one run per candidate
rtol (atol = rtol x ``--atol-factor``), all with ``stop = "t_end"`` and the same t_end, so that
every run analyses the same cycle: the preset's own t_end, or the end of the cycle where its
default run (N = 21, stop as configured) stops; at N = 100 capped at ``--t-end-cap`` seconds
(8 s: at least 3 cycles after the transient of every preset). Each headline metric's error
against the converged run, in the form the budget is judged in (``BUDGET``):

* relative (speeds, the wave speed ratio and every analysis variant of it, slip, amplitudes):
  |e| / (|converged| + floor), the floor a hundredth of the metric's size in the control case
  (1e-2 BL/s, BL or 1; as tests/golden.py, for a swimmer without fluid whose speed is rounding);
* work (net, positive, negative): against the gross work |W+| + |W-| (the net work of ``stiff``
  is a small difference of the two);
* phase lags: absolute, in cycles;
* heading drift: absolute, in rad/cycle (a straight swimmer's drift, 1e-4..1e-3 rad/cycle, is a
  difference of O(1) headings: a relative error of it is ill-conditioned).

The reference method is ``auto``'s at N = 21 (dopri5) and ark4 at N = 100: ``auto`` picks rkc for
the CPG drive there, an order-2 method that would need ~5e5 rhs calls per simulated second at
rtol 1e-10; the converged value does not depend on the method that converges to it. The loose
runs use ``auto`` (the default a user gets). Writes every (preset, N, rtol, atol) -> metric
errors, rhs calls and wall time to ``--out`` (JSON) and prints the table (also to ``--out`` with
the suffix .txt). The step count is not in the result's attributes (only ``nfev``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from anguilliform import load_config, simulate
from anguilliform.config import list_presets

RELATIVE = {
    **dict.fromkeys(("swim_speed",), 1e-2),  # BL/s
    **dict.fromkeys(("head_amplitude", "tail_amplitude"), 1e-2),  # BL
    **dict.fromkeys(("wave_speed_ratio", "slip"), 1e-2),  # 1
}
WORK = ("work_net", "work_positive", "work_negative")
CYCLES = ("phase_lag_24", "phase_lag_76", "phase_lag_harmonic_24", "phase_lag_harmonic_76")
RADIANS_PER_CYCLE = ("heading_drift",)
#: budget per form: relative 2e-4 (and work against the gross work), lags 1e-4 cycle, drift 2e-4 rad
BUDGET = {"relative": 2e-4, "work": 2e-4, "cycles": 1e-4, "rad_per_cycle": 2e-4}
CANDIDATES = (1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3)


def metrics(cfg) -> tuple[dict[str, float | None], dict[str, float]]:
    t0 = time.perf_counter()
    res = simulate(cfg)
    wall = time.perf_counter() - t0
    m = res.metrics()
    out: dict[str, float | None] = {
        k: m.get(k) for k in (*RELATIVE, *WORK, *CYCLES, *RADIANS_PER_CYCLE)
    }
    for name, v in (m.get("wave_speed_ratio_variants") or {}).items():
        out[f"wave_speed_ratio_variants.{name}"] = v
    attrs = res.dataset.attrs
    cost = {"nfev": int(attrs["nfev"]), "wall_s": round(wall, 3), "method": attrs["method"]}
    return out, cost  # type: ignore[return-value]


def form(key: str) -> str:
    if key in WORK:
        return "work"
    if key in CYCLES:
        return "cycles"
    if key in RADIANS_PER_CYCLE:
        return "rad_per_cycle"
    return "relative"


def error(key: str, got: float | None, ref: dict[str, float | None]) -> float | None:
    """The error of metric ``key`` against the converged ``ref``, over its budget (pass: <= 1);
    None where the metric is undefined in both runs, inf where in one only."""
    want = ref[key]
    if got is None and want is None:
        return None
    if got is None or want is None or not (math.isfinite(got) and math.isfinite(want)):
        return math.inf
    f = form(key)
    if f == "relative":
        e = abs(got - want) / (abs(want) + RELATIVE.get(key, 1e-2))
    elif f == "work":
        e = abs(got - want) / (abs(ref["work_positive"]) + abs(ref["work_negative"]))  # type: ignore[arg-type]
    else:
        e = abs(got - want)
    return e / BUDGET[f]


def t_end_of(preset: str) -> float:
    """The preset's own t_end (stop = 't_end'), or the end of the cycle its default run stops at."""
    cfg = load_config(preset)
    if cfg.simulation.stop == "t_end":
        return cfg.simulation.t_end
    return float(simulate(cfg).metrics()["cycle_end_s"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--presets", nargs="*", default=None, help="default: every preset")
    ap.add_argument("--n", nargs="*", type=int, default=[21, 100])
    ap.add_argument("--rtols", nargs="*", type=float, default=list(CANDIDATES))
    ap.add_argument("--atol-factor", type=float, default=1e-3, help="atol = rtol x this")
    ap.add_argument("--ref-rtol", type=float, default=1e-10)
    ap.add_argument("--ref-atol", type=float, default=1e-13)
    ap.add_argument("--t-end-cap", type=float, default=8.0, help="t_end cap at N > 21 (s)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/error_budget.json"))
    ap.add_argument(
        "--summarise", action="store_true", help="only print the table of an existing --out"
    )
    ap.add_argument(
        "--markdown",
        action="store_true",
        help="print the per-metric table of an existing --out at the old and the new default",
    )
    a = ap.parse_args()
    if a.markdown:
        print(markdown(json.loads(a.out.read_text())["rows"]))
        return
    if a.summarise:
        rows = json.loads(a.out.read_text())["rows"]
        table = summary(rows, sorted({r["rtol"] for r in rows}))
        print(table)
        a.out.with_suffix(".txt").write_text(table + "\n")
        return
    presets = a.presets or list_presets()
    rows = []
    for preset in presets:
        t_end21 = t_end_of(preset)
        drive = load_config(preset).drive.kind
        for n in a.n:
            t_end = t_end21 if n <= 21 else min(t_end21, a.t_end_cap)
            base = {"simulation.n_links": n, "simulation.stop": "t_end", "simulation.t_end": t_end}
            ref_method = "auto" if n <= 21 else "ark4"
            ref, ref_cost = metrics(
                load_config(
                    preset,
                    {
                        **base,
                        "simulation.rtol": a.ref_rtol,
                        "simulation.atol": a.ref_atol,
                        "simulation.method": ref_method,
                    },
                )
            )
            print(f"{preset} N={n} t_end={t_end:g} reference {ref_cost}", flush=True)
            for rtol in a.rtols:
                atol = rtol * a.atol_factor
                got, cost = metrics(
                    load_config(preset, {**base, "simulation.rtol": rtol, "simulation.atol": atol})
                )
                errs = {k: error(k, got.get(k), ref) for k in ref}
                finite = [e for e in errs.values() if e is not None]
                worst_key = max((k for k in errs if errs[k] is not None), key=lambda k: errs[k])  # type: ignore[arg-type,return-value]
                row = {
                    "preset": preset,
                    "drive": drive,
                    "n_links": n,
                    "t_end": t_end,
                    "rtol": rtol,
                    "atol": atol,
                    **cost,
                    "reference": {**ref_cost, "rtol": a.ref_rtol, "atol": a.ref_atol},
                    "worst": max(finite),
                    "worst_metric": worst_key,
                    "errors_over_budget": errs,
                    "raw_errors": {
                        k: (None if e is None else e * BUDGET[form(k)]) for k, e in errs.items()
                    },
                }
                rows.append(row)
                print(
                    f"  rtol {rtol:.0e} atol {atol:.0e} {cost['method']:6s} nfev {cost['nfev']:7d}"
                    f" wall {cost['wall_s']:6.2f}  worst/budget {row['worst']:.3g} ({worst_key})",
                    flush=True,
                )
            a.out.parent.mkdir(parents=True, exist_ok=True)
            a.out.write_text(json.dumps({"budget": BUDGET, "rows": rows}, indent=1) + "\n")
    table = summary(rows, a.rtols)
    print(table)
    a.out.with_suffix(".txt").write_text(table + "\n")


#: the accuracy levels of simulation.accuracy: each a multiple of BUDGET (default 2e-4 relative)
LEVELS = {"publication": 0.1, "default": 1.0, "exploration": 10.0}


def worst(row: dict, scale: float) -> float:
    """The row's largest error over ``scale`` times its budget (pass: <= 1)."""
    errs = [e for e in row["errors_over_budget"].values() if e is not None]
    return max(errs) / scale


def summary(rows: list[dict], rtols: list[float]) -> str:
    """Per preset and N, the worst error over the default budget at each rtol (pass: <= 1); then
    per accuracy level the loosest rtol passing for every preset of a (drive, N, method)."""
    head = "| preset | N | " + " | ".join(f"{r:.0e}" for r in rtols) + " |"
    lines = [head, "|" + "---|" * (len(rtols) + 2)]
    keys = sorted({(r["preset"], r["n_links"]) for r in rows}, key=lambda k: (k[1], k[0]))
    loosest: dict[str, dict[tuple[str, int, str], float]] = {lv: {} for lv in LEVELS}
    for preset, n in keys:
        sel = {r["rtol"]: r for r in rows if r["preset"] == preset and r["n_links"] == n}
        cells = [f"{worst(sel[r], 1.0):.2f}" if r in sel else "–" for r in rtols]
        lines.append(f"| {preset} | {n} | " + " | ".join(cells) + " |")
        ok = [r for r in sorted(rtols) if r in sel]
        kind = (sel[ok[0]]["drive"], n, sel[ok[0]]["method"])
        for level, scale in LEVELS.items():
            passing = 0.0
            for r in ok:  # the loosest rtol such that it and every tighter one pass
                if worst(sel[r], scale) > 1:
                    break
                passing = r
            loosest[level][kind] = min(loosest[level].get(kind, 1.0), passing)
    lines.append("")
    lines.append("(worst error over the default budget; <= 1 passes)")
    lines.append("loosest rtol passing for every preset, by level and (drive, N, method):")
    for level in LEVELS:
        for (drive, n, method), r in sorted(loosest[level].items()):
            lines.append(f"  {level:12s} {drive:10s} N={n:<4d} {method:6s} {r:.0e}")
    return "\n".join(lines)


#: metric groups of the published table (docs/performance.md, "Error budget"): the largest error
#: of the group, in its form (relative; work over the gross work; cycles; rad/cycle)
GROUPS = {
    "ratio": ("wave_speed_ratio",),
    "variants": ("wave_speed_ratio_variants.",),
    "speed": ("swim_speed",),
    "slip": ("slip",),
    "head amp.": ("head_amplitude",),
    "tail amp.": ("tail_amplitude",),
    "lags (cycle)": CYCLES,
    "work": WORK,
    "drift (rad/cycle)": RADIANS_PER_CYCLE,
}


def _group_error(row: dict, keys: tuple[str, ...]) -> float | None:
    errs = [
        e
        for k, e in row["raw_errors"].items()
        if e is not None and (k in keys or any(k.startswith(p) for p in keys if p.endswith(".")))
    ]
    return max(errs) if errs else None


def markdown(rows: list[dict]) -> str:
    """Per preset and N: each metric group's largest error at the old default (rtol 1e-6,
    atol 1e-9) and at the new one (``TOLERANCES["default"]`` of the preset's drive), and the rhs
    calls at both; a single value where the two tolerances are the same."""
    from anguilliform.config.tolerances import TOLERANCES

    def cell(v: float | None) -> str:
        return "–" if v is None else ("∞" if math.isinf(v) else f"{v:.1e}")

    head = "| preset | N | method | " + " | ".join(GROUPS) + " | rhs calls |"
    lines = [head, "|" + "---|" * (len(GROUPS) + 4)]
    keys = sorted({(r["preset"], r["n_links"]) for r in rows}, key=lambda k: (k[1], k[0]))
    for preset, n in keys:
        sel = {r["rtol"]: r for r in rows if r["preset"] == preset and r["n_links"] == n}
        old = sel[1e-6]
        new = sel[TOLERANCES["default"][old["drive"]][0]]
        cells = []
        for keys_ in GROUPS.values():
            a, b = _group_error(old, keys_), _group_error(new, keys_)
            same = old is new or (a is None and b is None)
            cells.append(cell(a) if same else f"{cell(a)} → {cell(b)}")
        calls = f"{old['nfev']}" if old is new else f"{old['nfev']} → {new['nfev']}"
        method = (
            old["method"] if old["method"] == new["method"] else f"{old['method']}/{new['method']}"
        )
        lines.append(f"| {preset} | {n} | {method} | " + " | ".join(cells) + f" | {calls} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
