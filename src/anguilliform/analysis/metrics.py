"""The scalar metrics of a run (spec §9) and their units, from the swimming, wave and work analyses.

Every function reads only the saved dataset (and its configuration), so metrics recomputed from a
result file equal those of the run. Lengths are reported in body lengths (BL), speeds in BL/s,
work in J over the last cycle (units: :data:`METRIC_UNITS`).

The analyses themselves live in :mod:`.swimming`, :mod:`.waves`, :mod:`.passage` and :mod:`.work`.
:data:`~.waves.VARIANTS` is also importable from here, where docs/metrics.md names it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ..config import Config
from .passage import RunWaves, local_wave_speed
from .swimming import last_cycle, swimming_metrics
from .waves import MIN_WAVE_R2, VARIANTS, wave_analysis, wave_speed_ratio_variants
from .work import muscle_work

#: Unit of every metric of :func:`compute_metrics` (docs/metrics.md); BL = body length. Shown by
#: the metrics table and ``run --json`` (``"units"``); "1": dimensionless.
METRIC_UNITS: dict[str, str] = {
    "swim_speed": "BL/s",
    "turning_radius": "BL",
    "head_amplitude": "BL",
    "tail_amplitude": "BL",
    "heading_drift": "rad/cycle",
    "heading": "rad",
    "cycle_start_s": "s",
    "cycle_end_s": "s",
    "curvature_wave_speed": "BL/s",
    "curvature_wave_speed_convex": "BL/s",
    "curvature_wave_speed_concave": "BL/s",
    "curvature_wave_speed_harmonic": "BL/s",
    "activation_wave_speed": "BL/s",
    "wave_speed_ratio": "1",
    "slip": "1",
    "phase_lag_24": "cycle",
    "phase_lag_76": "cycle",
    "phase_lag_harmonic_24": "cycle",
    "phase_lag_harmonic_76": "cycle",
    "cpg_frequency": "Hz",
    "work_net": "J/cycle",
    "work_positive": "J/cycle",
    "work_negative": "J/cycle",
    "simulated_time_s": "s",
    "wall_time_s": "s",
    "n_links": "1",
    "steady_reached": "boolean",
    "steady": "boolean",
    "speed_drift_per_cycle": "1",
    "curvature_wave_r2": "1",
    "curvature_wave_r2_harmonic": "1",
    "activation_wave_r2": "1",
    "notes": "",
    "heading_drift_spread": "1",
    "curvature_wave_local_min_position": "BL",
    "curvature_wave_tail_slowness": "1",
    "phase_lag_rostral": "cycle",
    "phase_lag_front_mean": "cycle",
    "wave_speed_ratio_variants": "1",
    "wave_speed_ratio_min": "1",
    "wave_speed_ratio_max": "1",
}
__all__ = ["METRIC_UNITS", "VARIANTS", "RunAnalysis", "compute_metrics", "per_joint_arrays"]


class RunAnalysis:
    """The wave analysis and the muscle work of one run, each computed on first use and kept.

    :func:`per_joint_arrays` and :func:`compute_metrics` both need them; the driver hands the
    same instance to both so that a run (every sweep point) analyses its waves and integrates its
    muscle work once. A failed wave analysis (ValueError: too few joints, no oscillation, too
    short a run) is kept too and raised again on every request.
    """

    def __init__(self, ds: xr.Dataset, config: Config) -> None:
        self.dataset, self.config = ds, config
        self.data = RunWaves(ds, config)  # the arrays and passage times the wave analyses share
        self._waves: dict[str, Any] | ValueError | None = None
        self._work: dict[str, np.ndarray] | None = None

    def waves(self) -> dict[str, Any]:
        """:func:`~.waves.wave_analysis` of the run (raises its ValueError)."""
        if self._waves is None:
            try:
                self._waves = wave_analysis(self.dataset, self.config, data=self.data)
            except ValueError as exc:
                self._waves = exc
        if isinstance(self._waves, ValueError):
            raise self._waves
        return self._waves

    def work(self) -> dict[str, np.ndarray]:
        """:func:`~.work.muscle_work` of the run: net, positive and negative work (J), (2, N−1)."""
        if self._work is None:
            self._work = muscle_work(self.dataset, self.config)
        return self._work


def compute_metrics(
    ds: xr.Dataset, config: Config, *, analysis: RunAnalysis | None = None
) -> dict[str, Any]:
    """All scalar metrics of a run; keys and units in docs/metrics.md and :data:`METRIC_UNITS`.

    ``analysis``: the run's :class:`RunAnalysis` when the caller has one (its waves and work are
    then not computed again); it must be of the same run as ``ds``.
    """
    if analysis is None:
        analysis = RunAnalysis(ds, config)
    m: dict[str, Any] = {}
    m.update(swimming_metrics(ds, config))
    notes: dict[str, str] = m.pop("notes")
    try:
        waves = analysis.waves()
    except ValueError as exc:  # too few joints in the region, no oscillation: waves undefined
        m.update(dict.fromkeys(_WAVE_KEYS))
        m["wave_speed_ratio_variants"] = {}
        notes["wave_speed_ratio"] = f"no wave analysis: {exc}"
        waves = None
    if waves is not None:
        _wave_metrics(m, waves, config, notes)
        _variant_metrics(m, ds, config, analysis, notes)
    if config.muscle_driven and "muscle_force" in ds:
        work = analysis.work()
        m["work_net"] = float(work["net"].sum())
        m["work_positive"] = float(work["positive"].sum())
        m["work_negative"] = float(work["negative"].sum())
    m["simulated_time_s"] = float(ds["time"].values[-1])
    m["wall_time_s"] = float(ds.attrs.get("wall_time_s", float("nan")))
    m["n_links"] = int(ds.sizes["link"])
    m["steady_reached"] = bool(ds.attrs.get("steady_reached", 0))
    if "cpg_phase" in ds:  # oscillator frequency over the last cycle, mean over the chain (Hz)
        t = ds["time"].values
        t0, t1 = last_cycle(ds, config)
        th = ds["cpg_phase"].values[:, ds["has_muscle"].values > 0]
        d = np.array([np.interp(t1, t, c) - np.interp(t0, t, c) for c in th.T])
        m["cpg_frequency"] = float(np.mean(d) / (2 * np.pi * (t1 - t0)))
    m["notes"] = notes  # {metric: why it is null}
    return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in m.items()}


#: The wave metrics, None when no wave analysis is possible.
_WAVE_KEYS = (
    "curvature_wave_speed",
    "curvature_wave_speed_convex",
    "curvature_wave_speed_concave",
    "curvature_wave_speed_harmonic",
    "activation_wave_speed",
    "wave_speed_ratio",
    "slip",
    "wave_speed_ratio_min",
    "wave_speed_ratio_max",
    "curvature_wave_r2",
    "curvature_wave_r2_harmonic",
    "activation_wave_r2",
    "curvature_wave_local_min_position",
    "curvature_wave_tail_slowness",
)


def _fitted(
    m: dict[str, Any], notes: dict[str, str], key: str, value: float, r2: float, what: str
) -> bool:
    """m[key] = value when the passage times fit a travelling wave (R² ≥ MIN_WAVE_R2), else None
    and a note; True when it fits."""
    ok = r2 >= MIN_WAVE_R2
    m[key] = value if ok else None
    if not ok:
        notes[key] = (
            f"the {what} passage times do not fit a travelling wave (R² = {r2:.3g} < {MIN_WAVE_R2:g})"
        )
    return ok


def _wave_metrics(
    m: dict[str, Any], waves: dict[str, Any], config: Config, notes: dict[str, str]
) -> None:
    r2_vex, r2_cave = waves["curvature_wave_r2_convex"], waves["curvature_wave_r2_concave"]
    m["curvature_wave_r2"] = min(r2_vex, r2_cave)
    m["curvature_wave_r2_harmonic"] = waves["curvature_wave_r2_harmonic"]
    m["activation_wave_r2"] = waves["activation_wave_r2"]
    vex = _fitted(
        m,
        notes,
        "curvature_wave_speed_convex",
        waves["curvature_wave_speed_convex"],
        r2_vex,
        "convex (maximal) curvature",
    )
    cave = _fitted(
        m,
        notes,
        "curvature_wave_speed_concave",
        waves["curvature_wave_speed_concave"],
        r2_cave,
        "concave (minimal) curvature",
    )
    curv = _fitted(
        m,
        notes,
        "curvature_wave_speed",
        waves["curvature_wave_speed"],
        m["curvature_wave_r2"],
        "convex or concave curvature",
    )
    _fitted(
        m,
        notes,
        "curvature_wave_speed_harmonic",
        waves["curvature_wave_speed_harmonic"],
        m["curvature_wave_r2_harmonic"],
        "curvature harmonic",
    )
    act = _fitted(
        m,
        notes,
        "activation_wave_speed",
        waves["activation_wave_speed"],
        m["activation_wave_r2"],
        "activation onset",
    )
    for key, ok in (("wave_speed_ratio", curv and act), ("slip", curv)):
        m[key] = None
        if not ok:
            notes[key] = "no travelling " + ("curvature wave" if not curv else "activation wave")
    if curv and act:
        m["wave_speed_ratio"] = waves["wave_speed_ratio"]
    if curv:
        m["slip"] = m["swim_speed"] / waves["curvature_wave_speed"]
    m["curvature_wave_local_min_position"] = m["curvature_wave_tail_slowness"] = None
    if not (vex and cave):
        notes["curvature_wave_local_min_position"] = "no travelling curvature wave"
        notes["curvature_wave_tail_slowness"] = "no travelling curvature wave"
    else:
        _local_speed_metrics(m, waves, config)
    _lag_metrics(m, waves, config)


def _variant_metrics(
    m: dict[str, Any],
    ds: xr.Dataset,
    config: Config,
    analysis: RunAnalysis,
    notes: dict[str, str],
) -> None:
    """The ratio under every analysis variant and their spread; all None (with a note) when the
    default analysis finds no travelling wave."""
    if m["wave_speed_ratio"] is None:
        m["wave_speed_ratio_variants"] = dict.fromkeys(VARIANTS)
        m["wave_speed_ratio_min"] = m["wave_speed_ratio_max"] = None
        notes["wave_speed_ratio_variants"] = notes["wave_speed_ratio"]
        return
    reasons: dict[str, str] = {}
    variants = wave_speed_ratio_variants(ds, config, data=analysis.data, reasons=reasons)
    m["wave_speed_ratio_variants"] = variants
    for name, why in reasons.items():
        notes[f"wave_speed_ratio_variants.{name}"] = why
    finite = [v for v in variants.values() if v is not None]
    m["wave_speed_ratio_min"] = min(finite) if finite else None
    m["wave_speed_ratio_max"] = max(finite) if finite else None


def _local_speed_metrics(m: dict[str, Any], waves: dict[str, Any], config: Config) -> None:
    # where the curvature wave is slowest along the body, and how much faster it is at the tail
    try:
        period = 1.0 / config.frequency
        grid, c_vex = local_wave_speed(waves["s"], waves["t_convex"], period)
        _, c_cave = local_wave_speed(waves["s"], waves["t_concave"], period)
        slowness = 0.5 * (1 / c_vex + 1 / c_cave)  # mean passage time per length (s/m)
        i = int(np.argmax(slowness))
        m["curvature_wave_local_min_position"] = float(grid[i] / config.body.length)
        # 1: slowest at the tail; < 1: faster towards the tail; <= 0: the tail tip bends first
        m["curvature_wave_tail_slowness"] = float(slowness[-1] / slowness[i])
    except (ValueError, np.linalg.LinAlgError):
        m["curvature_wave_local_min_position"] = m["curvature_wave_tail_slowness"] = None


def _lag_metrics(m: dict[str, Any], waves: dict[str, Any], config: Config) -> None:
    if "phase_lag" in waves:
        s_rel = waves["s"] / config.body.length
        m["phase_lag_rostral"] = float(waves["phase_lag"][0])
        m["phase_lag_front_mean"] = float(np.mean(waves["phase_lag"][s_rel <= 0.5]))
        for frac in (0.24, 0.76):
            m[f"phase_lag_{round(frac * 100)}"] = float(np.interp(frac, s_rel, waves["phase_lag"]))
            m[f"phase_lag_harmonic_{round(frac * 100)}"] = float(
                np.interp(frac, s_rel, waves["phase_lag_harmonic"])
            )


def per_joint_arrays(
    ds: xr.Dataset, config: Config, *, analysis: RunAnalysis | None = None
) -> xr.Dataset:
    """The dataset with the per-joint analysis added: ``phase_lag`` (joint), ``work_per_joint`` etc.

    ``analysis`` as in :func:`compute_metrics`.
    """
    if not config.muscle_driven or "muscle_force" not in ds:
        return ds.copy()
    if analysis is None:
        analysis = RunAnalysis(ds, config)
    nj = ds.sizes["joint"]
    lag = np.full(nj, np.nan)
    new: dict = {}
    try:
        waves = analysis.waves()
        lag[waves["region"]] = waves["phase_lag"]
        lag_h = np.full(nj, np.nan)
        lag_h[waves["region"]] = waves["phase_lag_harmonic"]
        new["phase_lag_harmonic"] = (
            "joint",
            lag_h,
            {
                "units": "1",
                "long_name": "phase lag, fraction of a cycle: onset -> max of the first harmonic of curvature",
            },
        )
    except ValueError:  # no waves to analyse (fewer than 3 active joints)
        pass
    new["phase_lag"] = (
        "joint",
        lag,
        {
            "units": "1",
            "note": "NaN at joints without muscles",
            "long_name": "phase lag, fraction of a cycle: onset -> max convex curvature",
        },
    )
    try:
        work = analysis.work()
    except ValueError:  # less than one cycle recorded: no last cycle to integrate over
        return ds.assign(new)
    for k, name in (
        ("net", "work_per_joint"),
        ("positive", "work_positive_per_joint"),
        ("negative", "work_negative_per_joint"),
    ):
        new[name] = (
            ("side", "joint"),
            work[k],
            {"units": "J", "long_name": f"{k} muscle work over the last cycle"},
        )
    return ds.assign(new)  # one merge (per-run overhead in sweeps)
