"""Readings of the source (spec §10), each recalibrated on its own, held to the published claims.

A *reading* is a set of configuration overrides applied to every experiment at once (never per
experiment). ``readings-search`` runs the §10 readings alone, every pair of them, and a
space-filling (Latin hypercube) design over the continuous axes; for each reading it root-finds
c_ζ so that its own control ratio is 0.78 (a failed calibration is recorded, not fatal), runs
every experiment the claims need, and scores the reading by the number of claims reproduced
(:mod:`anguilliform.experiments.claims`) and by the RMS distance of its ratios to the published ones.

The search runs on the sweep engine (:func:`anguilliform.experiments.sweep.run_sweep`: local processes or
Dask, resumable from its journal). The best readings ship as overlays ``readings/<name>.toml``
(the top one ``best_fit``), usable with every experiment (``--reading NAME``). They are **fitted
to the published ratios**: the defaults stay the spec's reading.
"""

from __future__ import annotations

import itertools
import json
import math
import time
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..config import ConfigError, load_config

__all__ = [
    "FITTED_LABEL",
    "calibrate_reading",
    "list_readings",
    "load_reading",
    "reading_overrides",
    "reading_points",
    "run_reading",
]

FITTED_LABEL = "fitted to the published ratios"

#: Discrete readings of spec §10 (axis values that depart from the defaults).
DISCRETE: dict[str, tuple[str, float]] = {
    "c_T = 2.7 (as printed)": ("tangential_coefficient", 2.7),
    "tangential law |v_par|^1/2 v_par": ("tangential_law", 1.0),
    "stiffness a b^3": ("stiffness_scaling", 1.0),
    "damping a b0 b^2": ("damping_scaling", 1.0),
    "link inertia as printed": ("link_inertia", 1.0),
    "alpha labels of (S 35)": ("alpha_labels", 1.0),
    "strain scale 0.6": ("strain_scale", 0.6),
    "muscle arm w = b": ("arm", 1.0),
    "P0 scaled with a b": ("stress_scaling", 1.0),
    "damping on phi-dot": ("damping_target", 1.0),
}

#: Axes of a reading: name -> (config key, value for code 0, value for code 1) for the
#: categorical ones; continuous ones map their number directly. Points hold numbers only.
CATEGORICAL: dict[str, tuple[str, Any, Any]] = {
    "tangential_law": ("fluid.tangential_law", "normal_velocity", "tangential_velocity"),
    "stiffness_scaling": ("body.stiffness_scaling", "ab2", "ab3"),
    "damping_scaling": ("body.damping_scaling", "ab3", "ab2"),
    "link_inertia": ("body.link_inertia", "rigid_link", "printed"),
    "alpha_labels": ("muscle.alpha_labels", "S30", "S35"),
    "arm": ("muscle.arm", "half_width", "full_width"),
    "stress_scaling": ("muscle.stress_scaling", "uniform", "area"),
    "damping_target": ("body.damping_target", "joint", "absolute"),
}
CONTINUOUS: dict[str, tuple[str, float, float, str]] = {  # key, low, high, scale
    "strain_scale": ("muscle.strain_scale", 0.4, 1.5, "linear"),
    "tangential_coefficient": ("fluid.tangential_coefficient", 1.35, 2.7, "linear"),
    "damping_factor": ("body.damping", 0.2, 5.0, "log"),  # × the control γ̄ (no_damping stays 0)
}
#: Axes of the space-filling design (continuous ones and categorical ones thresholded at ½).
LHS_AXES = (*CONTINUOUS, "stiffness_scaling", "damping_scaling", "damping_target", "arm",
            "stress_scaling")  # fmt: skip

#: Experiments each reading runs (the control is run by the calibration).
EXPERIMENTS = ("no_fluid", "no_taper", "no_damping", "no_lv", "no_lv_half", "no_length",
               "no_velocity", "freq_2hz", "stiff", "turn")  # fmt: skip


def reading_points(quick: bool = False, samples: int = 150, seed: int = 2026) -> list[dict]:
    """The search design: every §10 reading alone, every pair, and an LHS over :data:`LHS_AXES`.

    Each point is ``{"reading.<axis>": number}`` (categorical axes coded 0/1) plus
    ``"reading.id"``, its position in the design. Quick: the readings alone and 4 LHS points.
    """
    alone = [{f"reading.{a}": v} for a, v in DISCRETE.values()]
    pairs = [] if quick else [
        {f"reading.{a}": v, f"reading.{b}": w}
        for (a, v), (b, w) in itertools.combinations(DISCRETE.values(), 2)
    ]  # fmt: skip
    from scipy.stats import qmc

    n = 4 if quick else samples
    u = qmc.LatinHypercube(d=len(LHS_AXES), seed=seed).random(n)
    lhs = []
    for row in u:
        pt: dict[str, float] = {}
        for axis, x in zip(LHS_AXES, row, strict=True):
            if axis in CONTINUOUS:
                _, lo, hi, scale = CONTINUOUS[axis]
                v = (
                    10 ** (math.log10(lo) + x * math.log10(hi / lo))
                    if scale == "log"
                    else lo + x * (hi - lo)
                )
                pt[f"reading.{axis}"] = round(float(v), 4)
            else:
                pt[f"reading.{axis}"] = float(x >= 0.5)
        lhs.append(pt)
    # interleave the pairs with the space-filling points, so that a partial search covers both
    mixed = [p for pair in itertools.zip_longest(lhs, pairs) for p in pair if p is not None]
    return [{**p, "reading.id": float(i)} for i, p in enumerate([*alone, *mixed])]


def reading_overrides(point: dict[str, Any]) -> dict[str, Any]:
    """Configuration overrides (dotted keys) of a design point (see :func:`reading_points`)."""
    control = load_config("control")
    out: dict[str, Any] = {}
    for k, v in point.items():
        axis = k.removeprefix("reading.")
        if axis == "id":
            continue
        if axis in CATEGORICAL:
            key, off, on = CATEGORICAL[axis]
            out[key] = on if float(v) >= 0.5 else off
        elif axis == "damping_factor":
            out["body.damping"] = control.body.damping * float(v)
        elif axis in CONTINUOUS:
            out[CONTINUOUS[axis][0]] = float(v)
        elif "." in k and not k.startswith("reading."):
            out[k] = v  # a plain configuration key
        else:
            raise ConfigError(
                f"{k} = {v!r}: unknown reading axis (known: {', '.join([*CATEGORICAL, *CONTINUOUS])})"
            )
    return out


def describe(point: dict[str, Any]) -> str:
    """A short label of a reading: the overrides that depart from the defaults."""
    over = reading_overrides(point)
    control = load_config("control").to_dict()
    parts = []
    for k, v in over.items():
        sec, key = k.split(".")
        if control[sec].get(key) != v:
            parts.append(f"{key}={v:g}" if isinstance(v, float) else f"{key}={v}")
    return ", ".join(parts) or "defaults"


def _experiment_overrides(preset: str, reading: dict[str, Any]) -> dict[str, Any]:
    """A reading applied to a preset. The damping magnitude scales the preset's own γ̄, so that
    ``no_damping`` keeps γ̄ = 0."""
    over = dict(reading)
    if "body.damping" in over:
        base = load_config(preset).body.damping
        over["body.damping"] = base * over["body.damping"] / load_config("control").body.damping
    return over


def calibrate_reading(
    reading: dict[str, Any], target: float = 0.78, tol: float = 5e-4, max_evals: int = 12
) -> tuple[float, dict[str, Any], list[tuple[float, float]]]:
    """c_ζ with the reading's control ratio = target: secant steps from the shipped value, then
    bisection once bracketed. Raises ValueError when it fails (recorded by the search)."""
    from ..simulate import simulate

    evals: list[tuple[float, float]] = []
    cache: dict[float, dict[str, Any]] = {}

    def ratio(g: float) -> float:
        m = simulate(load_config("control", {**reading, "muscle.curvature_gain": g})).metrics()
        r = m["wave_speed_ratio"]
        if r is None or not math.isfinite(r):
            raise ValueError(f"c_zeta = {g:.4g}: no wave-speed ratio")
        cache[g] = m
        evals.append((g, float(r)))
        return float(r) - target

    g0 = load_config("control").muscle.curvature_gain
    a, fa = g0, ratio(g0)
    if abs(fa) < tol:
        return a, cache[a], evals
    b = g0 * (0.85 if fa > 0 else 1.2)  # the control ratio rises with c_ζ (measured)
    fb = ratio(b)
    # 1. secant steps (at most a factor 3) until the target is bracketed
    while fa * fb > 0 and abs(fb) >= tol and len(evals) < max_evals:
        slope = (fb - fa) / (b - a) if b != a else 0.0
        c = b - fb / slope if slope != 0 else b * 1.5
        c = float(np.clip(c, b / 3, b * 3))
        if not (0.1 <= c <= 2000):
            break
        a, fa, b, fb = b, fb, c, ratio(c)
    # 2. inside the bracket: regula falsi alternating with bisection (the ratio can jump where
    #    a curvature maximum changes sample, so plain regula falsi may stall)
    k = 0
    while fa * fb < 0 and abs(fb) >= tol and len(evals) < max_evals and abs(b - a) > 1e-3 * b:
        c = b - fb * (b - a) / (fb - fa) if k % 2 == 0 else 0.5 * (a + b)
        fc = ratio(c)
        if fa * fc < 0:
            b, fb = c, fc
        else:
            a, fa = c, fc
        k += 1
    # where the ratio jumps across the target (a curvature maximum changing sample) there is no
    # root: accept the closest point within 0.005 (the ratio is published to two digits)
    best = min(evals, key=lambda e: abs(e[1] - target))
    if abs(best[1] - target) <= max(tol, 5e-3):
        return best[0], cache[best[0]], evals
    raise ValueError(
        "calibration failed: ratios "
        + ", ".join(f"{r:.3f} at c_zeta {g:.3g}" for g, r in evals)
        + f" (target {target})"
    )


def run_reading(base: str, point: dict[str, Any], keep: str | None = None) -> dict[str, Any]:
    """Sweep-engine runner: calibrate one reading, run every experiment, score it.

    Never raises: a failed calibration or run is the row's status and error.
    """
    from ..simulate import simulate
    from .claims import count_reproduced, evaluate_claims, ratio_distance

    t0 = time.perf_counter()
    row: dict[str, Any] = {"status": "ok", "error": "", "metrics": {}, "wall_time_s": 0.0}
    try:
        reading = reading_overrides(point)
        g, control, evals = calibrate_reading(reading)
    except Exception as exc:
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}",
                   wall_time_s=time.perf_counter() - t0)  # fmt: skip
        return row
    metrics: dict[str, dict[str, Any]] = {"control": control}
    errors = []
    for name in EXPERIMENTS:
        over = {**_experiment_overrides(name, reading), "muscle.curvature_gain": g}
        try:
            metrics[name] = simulate(load_config(name, over)).metrics()
        except Exception as exc:  # one experiment failing leaves its claims "not run"
            errors.append(f"{name}: {type(exc).__name__}: {exc}")
    records = evaluate_claims(metrics)
    flat: dict[str, Any] = {
        "curvature_gain": g,
        "calibration_runs": len(evals),
        "calibration_residual": control["wave_speed_ratio"] - 0.78,
        "claims_reproduced": count_reproduced(records),
        "ratio_distance": ratio_distance(metrics),
        "control_swim_speed": control["swim_speed"],
        "control_slip": control["slip"],
    }
    for name, m in metrics.items():
        flat[f"ratio.{name}"] = m.get("wave_speed_ratio")
        flat[f"ratio_min.{name}"] = m.get("wave_speed_ratio_min")
        flat[f"ratio_max.{name}"] = m.get("wave_speed_ratio_max")
    for r in records:
        flat[f"claim.{r['id']}"] = float(r["verdict"] in ("reproduced", "qualitative: holds"))
    row["metrics"] = flat
    row["records"] = records
    if errors:
        row["error"] = "; ".join(errors)
    row["wall_time_s"] = time.perf_counter() - t0
    return row


# ---- shipped reading overlays --------------------------------------------------------------------


def _reading_dir() -> Any:
    return resources.files("anguilliform") / "readings"


def list_readings() -> dict[str, str]:
    """Shipped reading overlays and their one-line descriptions (all fitted to the claims)."""
    d = _reading_dir()
    if not d.is_dir():
        return {}
    out = {}
    for entry in sorted(d.iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            out[entry.name[:-5]] = str(tomllib.loads(entry.read_text()).get("description", ""))
    return out


def load_reading(name_or_path: str | Path) -> dict[str, Any]:
    """The dotted-key overrides of a reading overlay (a shipped name or a TOML file)."""
    path = Path(name_or_path)
    if path.suffix == ".toml" and path.exists():
        data = tomllib.loads(path.read_text())
    else:
        entry = _reading_dir() / f"{name_or_path}.toml"
        if not entry.is_file():
            names = ", ".join(list_readings()) or "none shipped"
            raise ConfigError(f"no reading named {str(name_or_path)!r} (readings: {names})")
        data = tomllib.loads(entry.read_text())
    out: dict[str, Any] = {}
    for sec, vals in data.items():
        if isinstance(vals, dict):
            out.update({f"{sec}.{k}": v for k, v in vals.items()})
    return out


def apply_reading(preset: str, reading: dict[str, Any]) -> dict[str, Any]:
    """Overrides that apply a reading overlay to a preset (damping magnitude relative, see
    :func:`_experiment_overrides`)."""
    over = dict(reading)
    if "body.damping_factor" in over:
        f = float(over.pop("body.damping_factor"))
        over["body.damping"] = load_config(preset).body.damping * f
    return over


def write_overlay(path: Path, name: str, point: dict[str, Any], row: dict[str, Any]) -> None:
    """Write a reading overlay TOML (the reading's overrides and its own c_ζ)."""
    import tomli_w

    over = reading_overrides(point)
    data: dict[str, dict[str, Any]] = {}
    for k, v in over.items():
        sec, key = k.split(".")
        if key == "damping":  # relative to each preset's own γ̄
            key, v = "damping_factor", v / load_config("control").body.damping
        data.setdefault(sec, {})[key] = v
    m = row["metrics"]
    data.setdefault("muscle", {})["curvature_gain"] = round(float(m["curvature_gain"]), 6)
    desc = (f"{FITTED_LABEL.capitalize()} (readings-search): {describe(point)}; "
            f"{int(m['claims_reproduced'])}/13 claims, RMS ratio distance {m['ratio_distance']:.3f}")  # fmt: skip
    head = f"description = {json.dumps(desc, ensure_ascii=False)}\n"
    path.write_text(head + "\n" + tomli_w.dumps(data))


# ---- the search ----------------------------------------------------------------------------------


def readings_search(
    out: Path,
    *,
    quick: bool = False,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    limit: int | None = None,
) -> dict[str, int]:
    """Run (or resume) the search into ``out`` and write its ranked report; returns the counts.

    ``limit`` runs only the first ``limit`` design points (the rest stay to be resumed).
    """
    from .sweep import SweepSpec, run_sweep

    points = [{"reading.id": -1.0}, *reading_points(quick)]  # the defaults first, for reference
    if limit is not None:
        points = points[:limit]
    spec = SweepSpec(name="readings-quick" if quick else "readings", base="control",
                     design="points", parameters={}, points_list=points,
                     meta_prefix="reading.")  # fmt: skip
    counts = run_sweep(spec, out, jobs=jobs, scheduler=scheduler, progress=progress,
                       runner=run_reading)  # fmt: skip
    search_report(out, quick=quick, total=len(reading_points(quick)) + 1)
    return counts


def ranked_rows(out: Path) -> list[dict[str, Any]]:
    """Finished readings from the journal, best first: most claims, then smallest distance."""
    from .sweep import Journal

    rows = list(Journal(out).rows.values())
    ok = [r for r in rows if r["status"] == "ok"]
    ok.sort(key=lambda r: (-r["metrics"]["claims_reproduced"], r["metrics"]["ratio_distance"]))
    return ok + [r for r in rows if r["status"] != "ok"]


def search_report(out: Path, *, quick: bool = False, total: int | None = None,
                  n_overlays: int = 3, overlay_dir: Path | None = None) -> Path:  # fmt: skip
    """Ranked table (``readings.md``, ``readings.csv``), figures, and the best readings' overlays."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .claims import CLAIMS

    rows = ranked_rows(out)
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    pub = {p.experiment: p.published for c in CLAIMS for p in c.parts
           if getattr(p, "label", "") == "ratio"}  # fmt: skip
    exps = ["control", *EXPERIMENTS[:-1]]
    exps = [e for e in exps if e in pub]
    header = ["rank", "reading", "c_ζ", "claims", "RMS Δratio", *exps]
    lines = [
        f"# Readings search{' (QUICK: a smoke test, not the search)' if quick else ''}\n",
        f"{len(rows)} of {total or len(rows)} readings finished: {len(ok)} calibrated and scored, "
        f"{len(failed)} failed. Each reading is recalibrated on its own (c_ζ root-found so that its "
        f"control ratio is 0.78), then every experiment is run. The best readings are "
        f"**{FITTED_LABEL}**: the package defaults stay the spec's reading.\n",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        "| – | published | – | – | – | " + " | ".join(f"{pub[e]:.2f}" for e in exps) + " |",
    ]
    csv = [",".join(["rank", "id", "reading", "status", "curvature_gain", "claims_reproduced",
                     "ratio_distance", *(f"ratio_{e}" for e in exps), "error"])]  # fmt: skip
    for i, r in enumerate(rows, 1):
        m = r["metrics"]
        label = "defaults (spec)" if r["point"].get("reading.id") == -1 else describe(r["point"])
        if r["status"] == "ok":
            vals = [f"{m.get(f'ratio.{e}'):.3f}" if m.get(f"ratio.{e}") is not None else "–"
                    for e in exps]  # fmt: skip
            lines.append(f"| {i} | {label} | {m['curvature_gain']:.3f} | {m['claims_reproduced']}/13 | "
                         f"{m['ratio_distance']:.3f} | " + " | ".join(vals) + " |")  # fmt: skip
        else:
            lines.append(
                f"| {i} | {label} | failed | – | – | " + " | ".join("–" for _ in exps) + " |"
            )
        csv.append(",".join([str(i), str(int(r["point"].get("reading.id", -1))), f'"{label}"',
                             r["status"], f"{m.get('curvature_gain', float('nan')):.6g}",
                             str(m.get("claims_reproduced", "")),
                             f"{m.get('ratio_distance', float('nan')):.6g}",
                             *(f"{m.get(f'ratio.{e}') or float('nan'):.6g}" for e in exps),
                             '"' + r["error"].replace('"', "'")[:300] + '"']))  # fmt: skip
    lines.append("")
    (out / "readings.csv").write_text("\n".join(csv) + "\n")
    if ok:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
        counts = [r["metrics"]["claims_reproduced"] for r in ok]
        a1.hist(counts, bins=np.arange(-0.5, 14), color="0.5")
        d = next((r for r in ok if r["point"].get("reading.id") == -1), None)
        if d is not None:
            a1.axvline(d["metrics"]["claims_reproduced"], color="C3", label="defaults")
            a1.legend(fontsize=8)
        a1.set_xlabel("claims reproduced (of 13)")
        a1.set_ylabel("readings")
        x = np.arange(len(exps))
        a2.plot(x, [pub[e] for e in exps], "ks", ms=8, label="published")
        for k, r in enumerate(ok[:5]):
            m = r["metrics"]
            lo = [m.get(f"ratio_min.{e}") or np.nan for e in exps]
            hi = [m.get(f"ratio_max.{e}") or np.nan for e in exps]
            v = [m.get(f"ratio.{e}") or np.nan for e in exps]
            a2.errorbar(x + 0.08 * (k + 1), v, yerr=[np.subtract(v, lo), np.subtract(hi, v)],
                        fmt="o", ms=4, capsize=2, label=f"#{k + 1}: {m['claims_reproduced']}/13")  # fmt: skip
        if d is not None:
            a2.plot(x - 0.08, [d["metrics"].get(f"ratio.{e}") or np.nan for e in exps], "x",
                    color="C3", label="defaults")  # fmt: skip
        a2.set_xticks(x, exps, rotation=40, fontsize=7)
        a2.set_ylabel("wave-speed ratio")
        a2.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(out / "readings.png", dpi=100)
        plt.close(fig)
        lines.append(
            "![Left: histogram of claims reproduced per reading; right: ratio per experiment of "
            "the five best readings against the published values](readings.png)\n\n"
            "*Left: how many claims each reading reproduces (red: the defaults). Right: the "
            "ratio per experiment of the five best readings (bars: analysis spread) against the "
            "published values (black squares).*\n"
        )
    if overlay_dir is not None:
        overlay_dir.mkdir(parents=True, exist_ok=True)
        best = [r for r in ok if r["point"].get("reading.id") != -1][:n_overlays]
        for k, r in enumerate(best):
            name = "best_fit" if k == 0 else f"fit_{k + 1}"
            write_overlay(overlay_dir / f"{name}.toml", name, r["point"], r)
            lines.append(f"Shipped as reading `{name}`: {describe(r['point'])}.\n")
    (out / "readings.md").write_text("\n".join(lines))
    return out / "readings.md"
