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
units above, is 11 rtol (``control_combined``'s convex wave speed, ``freq_2hz``'s lag at 24 %: at 2 Hz a
time error is twice the fraction of a cycle); ``K = 30`` is nearly three times that.
A CPG is autonomous: a common shift of its oscillators' phases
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

from anguilliform import Swimmer, load_config, simulate
from anguilliform.analysis.swimming import STILL
from anguilliform.config import list_presets
from anguilliform.numerics.policy import solver_method, solver_tolerances

PATH = Path(__file__).parent / "data" / "golden_metrics.json"
#: Not held, each for a reason: the wall time is measured, not computed. Ill-conditioned, while
#: what they are computed from is held: the position of the slowest local wave speed (an argmax
#: over a grid) and the tail's slowness (a ratio of derivatives of the passage times; 38 rtol over
#: step sequences in no_fluid), from the wave fits; the spread of the heading drift, a ratio whose
#: denominator, a straight swimmer's mean drift, is a difference of O(1) headings (0.7 % over a
#: rounding-level change of c_ζ), from the drift; the lag at the first active joint, where the
#: curvature's amplitude is smallest and its extremum least well timed (26 rtol in
#: control_combined), from the lags at 24 % and 76 %; the extremes over the ten analysis variants,
#: which are their worst-conditioned members (a two-cycle fit of a CPG's passage times moves by
#: 2.7e-4 over step sequences, 50 times the default ratio), from the default ratio.
VOLATILE = {
    "wall_time_s",
    "curvature_wave_local_min_position",
    "curvature_wave_tail_slowness",
    "heading_drift_spread",
    "phase_lag_rostral",
    "wave_speed_ratio_min",
    "wave_speed_ratio_max",
}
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
    **dict.fromkeys(("wave_speed_ratio", "slip"), 1e-2),  # 1
    "cpg_frequency": 1e-2,  # Hz
}
WORK = {"work_net", "work_positive", "work_negative"}  # J/cycle
CYCLES = {
    "phase_lag_24",
    "phase_lag_76",
    "phase_lag_harmonic_24",
    "phase_lag_harmonic_76",
    "phase_lag_front_mean",
}
RADIANS = {"heading", "heading_drift"}
#: dimensionless and absolute: an R² of the wave fit lies in [0, 1]
UNIT = {"curvature_wave_r2", "curvature_wave_r2_harmonic", "activation_wave_r2"}
#: the speed's drift per cycle |Δv| / max(v, STILL) is a difference of two nearly equal speeds over
#: one of them: its error is the speeds' absolute error over that divisor, compared as the speed is
SPEED_DRIFT = {"speed_drift_per_cycle"}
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


def run_tolerances(name: str) -> tuple[float, float]:
    """(rtol, atol) of preset ``name``'s default run: its configuration's, or its method's where
    the accuracy level has an entry for it (``numerics.policy.solver_tolerances``)."""
    sw = Swimmer.from_config(load_config(name))
    return solver_tolerances(sw, solver_method(sw))


def allowed_multiple(name: str, golden: Mapping[str, float]) -> float:
    """``K rtol``, times the number of simulated cycles for a CPG (module docstring)."""
    cfg = load_config(name)
    cycles = golden["simulated_time_s"] * cfg.frequency if cfg.drive.kind == "cpg" else 1.0
    return K * run_tolerances(name)[0] * cycles


def normalised_error(k: str, g: float, w: float, want: Mapping[str, float]) -> float:
    """The difference of metric ``k`` (``g`` against golden ``w``) in its well-conditioned form,
    divided by its scale (module docstring), so that it is compared with ``K rtol``."""
    if k in RELATIVE:
        return abs(g - w) / (abs(w) + RELATIVE[k])
    if k in WORK:
        return abs(g - w) / (abs(want["work_positive"]) + abs(want["work_negative"]))
    if k in SPEED_DRIFT:
        v = abs(want["swim_speed"])
        return abs(g - w) * max(v, STILL) / (v + RELATIVE["swim_speed"])
    if k in CYCLES or k in RADIANS or k in UNIT:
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


#: The default accuracy budget (docs/performance.md, "Error budget"): at its preset's default
#: tolerance every headline metric is within this of its converged value (relative; lags in cycles)
BUDGET = 2e-4


def assert_within_solver_tolerance(name: str, got: dict) -> None:
    """``got`` (the metrics of preset ``name`` by another method at rtol 1e-6) against the golden
    record (dopri5 at the preset's default tolerance), in :func:`normalised_error`. Both keep each
    step's error below rtol, but their global errors differ: ~50 rtol over a 5-20 s run (rosw,
    order 3), so at rtol 1e-6 the metrics agree to 1e-4; the angles (a straight swimmer's heading
    drift of 1e-4..1e-3 rad is a difference of O(1) headings), whose errors do not accumulate in
    the relative form, to 1e-5 rad, and the turning radius through its curvature with the same
    error on the drift. A golden record made at a looser default than 1e-6 (the prescribed drive;
    ark4 on the muscle drive, :data:`~anguilliform.config.tolerances.METHOD_TOLERANCES`) is itself
    within :data:`BUDGET` of the converged value, which adds to both."""
    want = json.loads(PATH.read_text())[name]
    looser = run_tolerances(name)[0] > 1e-6
    bad = {}
    for k, w in want.items():
        err = normalised_error(k, got.get(k, math.nan), w, want)
        allowed = 1e-5 if k in RADIANS or k in CURVATURE else 1e-4
        if not err <= allowed + (BUDGET if looser else 0.0):
            bad[k] = (got.get(k), w, err)
    assert not bad, bad


def spread(name: str) -> dict[str, float]:
    """Each golden metric's largest difference between five step sequences of preset ``name``
    (rtol scaled by 1 ± 1e-3, 1 + 1e-6, 1 + 1e-9, 1), in :func:`normalised_error` over ``rtol``:
    the measurement behind ``K`` (module docstring; ``python -m tests.golden --spread``)."""
    want = json.loads(PATH.read_text())[name]
    rtol, atol = run_tolerances(name)
    runs = [
        preset_metrics(name, {"simulation.rtol": rtol * f, "simulation.atol": atol})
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
