"""Golden metrics of every shipped preset: recorded once, held by ``test_golden.py``.

Regenerate only when a change of results is intended (and say so in the commit):
``python -m tests.golden``. Every preset runs with its own configuration and the solver it selects.

How far a metric may move without a change of the model or the solver
--------------------------------------------------------------------
A run is fixed by its configuration, but not its last bits: another numpy, scipy, numba or LLVM
changes the rounding of a sum or of ``sin``, and an adaptive controller turns a rounding-level
change into a different step sequence as soon as one accept/reject decision or step-size ratio
tips. From there the two runs differ by their local truncation errors, each step's held below
``rtol`` (relative to the state) by the controller, accumulated with the stability of the flow.
So the allowed difference of a metric is ``K rtol`` times its scale, in a form that is well
conditioned:

* **relative** (speeds, amplitudes, wave speeds and their ratio, slip, the CPG's frequency): a
  passage time or an extremum is shifted by ``~rtol`` of the period, a regression of such times by
  less: ``K rtol (|golden| + s)``, with a floor ``s``, a hundredth of the metric's size in the
  control case (1e-2 BL/s, BL or 1), for quantities that vanish (a swimmer without fluid moves
  1e-8 BL/s by rounding).
* **work** (net, positive, negative): each is an integral of force times velocity; the net work is
  the difference of the positive and negative parts (3 of 137 mJ in ``stiff``), so all three are
  compared relative to the gross work ``|W+| + |W−|``.
* **absolute in cycles** (phase lags): a lag is a difference of two times divided by the period,
  so its error is ``~rtol`` cycle whatever its value (lags cross zero): ``K rtol`` cycle.
* **absolute in radians** (``heading``, ``heading_drift``): angles of O(1) rad held to ``rtol``;
  a straight swimmer's drift per cycle (1e-4 rad) is a difference of two O(1) headings, and a
  relative comparison of it would be ill-conditioned: ``K rtol`` rad.
* **path curvature** (``turning_radius`` R = distance per cycle / drift per cycle): R of a straight
  swimmer (4e3 BL) is the inverse of a drift at rounding level and moves by 0.2 % between library
  versions; its well-conditioned form is the path curvature 1/R = drift / distance, whose error is
  the drift's, ``K rtol`` rad, divided by the distance per cycle R |drift| (BL).
* **exact**: integers and times fixed by the configuration and by the steady stop's cycle count
  (``cycle_start_s``, ``cycle_end_s``, ``simulated_time_s``, ``n_links``): a steady stop one
  cycle later is a change of behaviour.

**K.** A forced swimmer (muscles or prescribed curvature driven by the clock) is phase-locked to its
drive: errors do not accumulate along the cycle. Over five step sequences per preset (rtol scaled by
1 ± 1e-3, 1 + 1e-6, 1 + 1e-9, 1) the largest spread of any metric of the 16 forced presets, in the
units above, is 14 rtol (``freq_2hz``'s lag at 24 %: at 2 Hz a time error is twice the fraction of
a cycle); ``K = 30`` is twice that. A CPG is autonomous: a common shift of its oscillators' phases
is neutrally stable, so each cycle's phase error stays and they add up over the run. The allowed
difference of a CPG-driven preset is therefore ``K rtol`` per simulated cycle (10 cycles: 300 rtol;
spreads measured: 76 rtol, ``cpg``'s heading).

A metric the golden record holds but this table does not classify fails the test: its
conditioning must be decided, not defaulted. ``test_golden.py`` also shows that the comparison
catches a real change: a c_ζ perturbed by 1e-4 relative fails it, a perturbation by 1e-12 does
not.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path

from anguilliform import load_config, simulate
from anguilliform.config import list_presets

PATH = Path(__file__).parent / "data" / "golden_metrics.json"
#: not held: the wall time is measured, not computed; the position of the slowest local wave speed
#: is an argmax over a grid and the tail's slowness a ratio of derivatives of the passage times,
#: both ill-conditioned (38 rtol over step sequences in no_fluid), while the passage-time fits
#: they are computed from are held (the wave speeds)
VOLATILE = {"wall_time_s", "curvature_wave_local_min_position", "curvature_wave_tail_slowness"}
K = 30.0  # allowed multiple of the solver's rtol for a forced swimmer (module docstring)

#: natural scale (floor of the relative comparison) of each relative metric, in its unit
RELATIVE: dict[str, float] = {
    **dict.fromkeys(
        (
            "swim_speed",
            "activation_wave_speed",
            "curvature_wave_speed",
            "curvature_wave_speed_convex",
            "curvature_wave_speed_concave",
            "curvature_wave_speed_harmonic",
        ),
        1e-2,
    ),  # BL/s
    **dict.fromkeys(("head_amplitude", "tail_amplitude"), 1e-2),  # BL
    **dict.fromkeys(
        (
            "wave_speed_ratio",
            "wave_speed_ratio_min",
            "wave_speed_ratio_max",
            "slip",
            "curvature_wave_r2",
            "activation_wave_r2",
        ),
        1e-2,
    ),  # 1
    "cpg_frequency": 1e-2,  # Hz
}
WORK = {"work_net", "work_positive", "work_negative"}  # J/cycle
CYCLES = {
    "phase_lag_24",
    "phase_lag_76",
    "phase_lag_harmonic_24",
    "phase_lag_harmonic_76",
    "phase_lag_rostral",
    "phase_lag_front_mean",
}
RADIANS = {"heading", "heading_drift", "speed_drift_per_cycle", "heading_drift_spread"}
EXACT = {"cycle_start_s", "cycle_end_s", "simulated_time_s", "n_links"}
CURVATURE = {"turning_radius"}


def preset_metrics(name: str, overrides: Mapping[str, object] | None = None) -> dict[str, float]:
    """The scalar, finite metrics of one preset's run (with ``overrides`` as ``--set`` gives)."""
    metrics = simulate(load_config(name, overrides)).metrics()
    return {
        k: float(v)
        for k, v in metrics.items()
        if isinstance(v, int | float)
        and not isinstance(v, bool)
        and math.isfinite(v)
        and k not in VOLATILE
    }


def allowed_multiple(name: str, golden: Mapping[str, float]) -> float:
    """``K rtol``, times the number of simulated cycles for a CPG (module docstring)."""
    cfg = load_config(name)
    cycles = golden["simulated_time_s"] * cfg.frequency if cfg.drive.kind == "cpg" else 1.0
    return K * cfg.simulation.rtol * cycles


def normalised_error(k: str, g: float, w: float, want: Mapping[str, float]) -> float:
    """The difference of metric ``k`` (``g`` against golden ``w``) in its well-conditioned form,
    divided by its scale (module docstring), so that it is compared with ``K rtol``."""
    if k in RELATIVE:
        return abs(g - w) / (abs(w) + RELATIVE[k])
    if k in WORK:
        return abs(g - w) / (abs(want["work_positive"]) + abs(want["work_negative"]))
    if k in CYCLES or k in RADIANS:
        return abs(g - w)
    if k in EXACT:
        return 0.0 if g == w else math.inf
    if k in CURVATURE:  # 1/R against the drift's error over the distance per cycle R |drift|
        if g == 0 or not math.isfinite(g):
            return math.inf
        return abs(1 / g - 1 / w) * abs(w * want["heading_drift"])
    raise KeyError(f"golden metric {k!r} has no declared conditioning (tests/golden.py)")


def differences(
    got: Mapping[str, float], want: Mapping[str, float], tol: float
) -> dict[str, tuple[float, float, float]]:
    """The metrics of ``want`` that ``got`` misses by more than ``tol`` (:func:`allowed_multiple`)
    in :func:`normalised_error`: name -> (got, golden, normalised error); missing ones fail."""
    bad = {}
    for k, w in want.items():
        g = got.get(k, math.nan)
        err = normalised_error(k, g, w, want)
        if not err <= tol:  # NaN (missing) fails
            bad[k] = (g, w, err)
    return bad


def assert_within_solver_tolerance(name: str, got: dict) -> None:
    """``got`` (the metrics of preset ``name`` by another method at rtol 1e-6) against the golden
    record (dopri5 at rtol 1e-6). Both keep each step's error below rtol; the global error of a
    5-20 s run is ~50 rtol (rosw, order 3), so the metrics agree to 1e-4 relative (1e-7 absolute for
    quantities that vanish). The heading drift of a straight swimmer (1e-4..1e-3 rad) is a
    difference of O(1) headings: absolute 1e-5 rad; the turning radius (path / drift) is checked
    through its curvature 1/R with the same absolute error on the drift."""
    want = json.loads(PATH.read_text())[name]
    drift = {"heading_drift", "turning_radius"}
    bad = {
        k: (got[k], v)
        for k, v in want.items()
        if k not in drift and not math.isclose(got[k], v, rel_tol=1e-4, abs_tol=1e-7)
    }
    assert not bad
    assert abs(got["heading_drift"] - want["heading_drift"]) < 1e-5
    per_rad = 1 / (want["turning_radius"] * want["heading_drift"])
    assert abs(1 / got["turning_radius"] - 1 / want["turning_radius"]) < 1e-5 * abs(per_rad)


def spread(name: str) -> dict[str, float]:
    """Each golden metric's largest difference between five step sequences of preset ``name``
    (rtol scaled by 1 ± 1e-3, 1 + 1e-6, 1 + 1e-9, 1), in :func:`normalised_error` over ``rtol``:
    the measurement behind ``K`` (module docstring; ``python -m tests.golden --spread``)."""
    want = json.loads(PATH.read_text())[name]
    rtol = load_config(name).simulation.rtol
    runs = [
        preset_metrics(name, {"simulation.rtol": rtol * f})
        for f in (1 + 1e-3, 1 - 1e-3, 1 + 1e-6, 1 + 1e-9, 1.0)
    ]
    out = {}
    for k in want:
        if not all(k in r for r in runs):
            out[k] = math.inf  # not computed in some runs
            continue
        errors = [normalised_error(k, a[k], b[k], b) for a in runs for b in runs]
        out[k] = max(errors) / rtol
    return out


def record(names: list[str]) -> dict[str, dict[str, float]]:
    return {name: preset_metrics(name) for name in names}


if __name__ == "__main__":
    import sys

    args = sys.argv[1:]
    if args[:1] == ["--spread"]:
        for name in args[1:] or sorted(json.loads(PATH.read_text())):
            worst = sorted(spread(name).items(), key=lambda kv: -kv[1])[:3]
            print(name, ", ".join(f"{k} {v:.1f}" for k, v in worst), flush=True)
    else:
        golden = json.loads(PATH.read_text())
        golden.update(record(args or list_presets()))
        PATH.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
        print(f"wrote {PATH}: {', '.join(args) or 'every preset'}")
