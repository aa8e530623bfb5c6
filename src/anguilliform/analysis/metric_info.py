"""What each metric of :func:`~.metrics.compute_metrics` is, in words (a CF ``long_name``), and
its unit in UDUNITS form for the files that hold metrics as variables (the sweep's table).

:data:`~.metrics.METRIC_UNITS` keeps the units the metrics table and ``run --json`` show (BL/s,
cycle, boolean); :func:`cf_metric_attrs` turns them into CF attributes: a body length is the unit
of length of the metric, so BL/s is ``1/s`` and BL is ``1``, a fraction of a cycle is ``1``, a
quantity per cycle has its own unit (the long name says "per cycle"), a boolean is a flag 0/1.
"""

from __future__ import annotations

from typing import Any

__all__ = ["METRIC_LONG_NAMES", "cf_metric_attrs", "cf_unit"]

#: One line per metric (docs/metrics.md has the full definitions).
METRIC_LONG_NAMES: dict[str, str] = {
    "swim_speed": "swimming speed over the last cycle, body lengths per second",
    "turning_radius": "turning radius of a steady turn, body lengths",
    "head_amplitude": "lateral half amplitude of the head, body lengths",
    "tail_amplitude": "lateral half amplitude of the tail, body lengths",
    "heading_drift": "change of the swimming direction per cycle (counter-clockwise > 0)",
    "heading": "direction of the last cycle's displacement",
    "cycle_start_s": "start of the cycle the metrics come from",
    "cycle_end_s": "end of the cycle the metrics come from",
    "curvature_wave_speed": "curvature wave speed (mean of convex and concave), body lengths per second",
    "curvature_wave_speed_convex": "speed of the maximal convex curvature, body lengths per second",
    "curvature_wave_speed_concave": "speed of the maximal concave curvature, body lengths per second",
    "curvature_wave_speed_harmonic": "speed of the curvature's first harmonic, body lengths per second",
    "activation_wave_speed": "activation wave speed, body lengths per second",
    "wave_speed_ratio": "curvature wave speed / activation wave speed",
    "slip": "swimming speed / curvature wave speed",
    "phase_lag_24": "phase lag activation onset to maximal convex curvature at 24 % of l, cycles",
    "phase_lag_76": "phase lag activation onset to maximal convex curvature at 76 % of l, cycles",
    "phase_lag_harmonic_24": "phase lag to the curvature's first harmonic at 24 % of l, cycles",
    "phase_lag_harmonic_76": "phase lag to the curvature's first harmonic at 76 % of l, cycles",
    "cpg_frequency": "mean CPG oscillator frequency over the last cycle",
    "work_net": "net muscle work of all muscles over the last cycle",
    "work_positive": "positive muscle work of all muscles over the last cycle",
    "work_negative": "negative muscle work of all muscles over the last cycle",
    "simulated_time_s": "simulated time",
    "wall_time_s": "wall-clock time of the run",
    "n_links": "number of links N",
    "steady_reached": "the steady stop fired",
    "steady": "the run swims steadily (its metrics are not transients)",
    "speed_drift_per_cycle": "relative change of the cycle-mean speed between the last two cycles",
    "curvature_wave_r2": "R² of the curvature passage-time fit",
    "curvature_wave_r2_harmonic": "R² of the harmonic curvature passage-time fit",
    "activation_wave_r2": "R² of the activation passage-time fit",
    "heading_drift_spread": "(max - min) / |mean| of the heading drift of the last three cycles",
    "curvature_wave_local_min_position": "where the local curvature wave speed is lowest, fraction of l",
    "curvature_wave_tail_slowness": "passage time per length at the tail / its maximum",
    "phase_lag_rostral": "phase lag at the most rostral active joint, cycles",
    "phase_lag_front_mean": "mean phase lag over s <= 0.5 l, cycles",
    "wave_speed_ratio_min": "smallest wave-speed ratio over the analysis variants",
    "wave_speed_ratio_max": "largest wave-speed ratio over the analysis variants",
}

#: Units written in body lengths, cycles or words, and their UDUNITS form.
_CF_UNITS = {
    "": "1",
    "dimensionless": "1",
    "body lengths": "1",
    "BL": "1",
    "BL/s": "1/s",
    "cycle": "1",
    "rad/cycle": "rad",
    "J/cycle": "J",
    "rad/s per unit strain": "rad/s",
}


def cf_unit(unit: str) -> str:
    """A unit as UDUNITS reads it: body lengths and cycles are ratios (``BL/s`` -> ``1/s``); a
    list of units (a key with one tolerance per kind of state) is ``1``."""
    if "," in unit:
        return "1"
    return _CF_UNITS.get(unit, unit)


def cf_metric_attrs(name: str, unit: str) -> dict[str, Any]:
    """The CF attributes of a metric held as a variable: ``long_name`` and ``units`` (booleans:
    ``flag_values`` 0, 1 instead of units)."""
    long_name = METRIC_LONG_NAMES.get(name, name.replace("_", " "))
    if unit == "boolean":
        return {"long_name": long_name, "flag_values": [0, 1], "flag_meanings": "false true"}
    return {"long_name": long_name, "units": cf_unit(unit)}
