"""Experiments beyond the source with the CPG drive (docs/cpg.md)."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .._version import __version__
from ..analysis.swimming import swimming_metrics
from ..config import load_config
from ..driver import Result, simulate
from ..model.swimmer import Swimmer

__all__ = ["REPORT_GAINS", "cached_perturbations", "cycle_series", "perturbation"]


def cycle_series(res: Result) -> dict[str, np.ndarray]:
    """Per-cycle swim speed and tail amplitude (BL/s, BL) for every full cycle of a run."""
    ds, cfg = res.dataset, res.config
    period = 1.0 / cfg.frequency
    t = ds["time"].values
    ends = period * np.arange(1, int(np.floor(t[-1] / period + 1e-9)) + 1)
    ends = ends[ends - period >= t[0] - 1e-9]
    speed, amp = [], []
    for e in ends:
        sub = ds.isel(time=np.flatnonzero((t >= e - period - 1e-9) & (t <= e + 1e-9)))
        m = swimming_metrics(sub, cfg)
        speed.append(m["swim_speed"])
        amp.append(m["tail_amplitude"])
    return {"cycle_end": ends, "swim_speed": np.array(speed), "tail_amplitude": np.array(amp)}


def perturbation(
    gain: float,
    *,
    t_push: float = 8.0,
    t_end: float = 20.0,
    yaw_kick: float = 3.0,
    head_fraction: float = 0.25,
    tolerance: float = 0.02,
    overrides: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A lateral push mid-swim: at ``t_push`` the links of the front ``head_fraction`` of the body
    get an extra angular velocity ``yaw_kick`` (rad/s), bending the head sideways. Returns the
    recovery time: from the push to the end of the first cycle after which every cycle's tail
    amplitude stays within ``tolerance`` (relative) of the same cycle of the unpushed continuation.
    """
    over = {"simulation.stop": "t_end", "cpg.feedback_gain": gain, **(overrides or {})}
    before = simulate(load_config("cpg", {**over, "simulation.t_end": t_push}))
    sw = Swimmer.from_config(before.config)
    y = sw.layout.from_dataset(before.dataset)
    front = np.flatnonzero(sw.s_link < head_fraction * before.config.body.length)
    cfg = load_config("cpg", {**over, "simulation.t_end": t_end})
    unpushed = cycle_series(simulate(cfg, initial=before))  # exact restart: its own reference
    y[sw.layout.block("omega").start + front] += yaw_kick
    cs = cycle_series(simulate(cfg, initial_state=y, t_start=t_push))
    ref = unpushed["tail_amplitude"]
    dev = np.abs(cs["tail_amplitude"] / ref - 1)
    bad = np.flatnonzero(dev > tolerance)
    recovered = bad.size == 0 or bad[-1] < dev.size - 1
    t_rec = float(cs["cycle_end"][bad[-1]] - t_push) if bad.size else 0.0
    return {
        "gain": gain,
        "recovery_time_s": t_rec if recovered else None,
        "recovered": bool(recovered),
        "tail_amplitude_unpushed": ref,
        "cycle_end": cs["cycle_end"],
        "tail_amplitude": cs["tail_amplitude"],
        "swim_speed": cs["swim_speed"],
    }


#: Feedback gains (rad/s per unit strain) of the report's perturbation experiment.
REPORT_GAINS = (0.0, 20.0, -20.0)


def cached_perturbations(
    path: Path, gains: Sequence[float] = REPORT_GAINS, **options: Any
) -> list[dict[str, Any]]:
    """:func:`perturbation` at each gain (with ``options``), read from ``path`` (JSON) when it was
    computed by this version for the same configuration, else computed and written there atomically.

    The reproduction runs this with its other runs, so that writing the report starts no
    simulation and a rerun reuses the result like any run file.
    """
    key = hashlib.sha256(
        json.dumps([__version__, load_config("cpg").to_toml(), list(gains), options]).encode()
    ).hexdigest()
    if path.exists():
        try:
            stored = json.loads(path.read_text())
            if stored.get("key") == key:
                return [_from_json(r) for r in stored["runs"]]
        except (OSError, ValueError, KeyError):
            pass  # unreadable or of another version: recompute
    runs = [perturbation(g, **options) for g in gains]
    write_text_atomic(path, json.dumps({"key": key, "runs": [_to_json(r) for r in runs]}))
    return runs


def _to_json(run: dict[str, Any]) -> dict[str, Any]:
    return {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in run.items()}


def _from_json(run: dict[str, Any]) -> dict[str, Any]:
    return {k: np.asarray(v, float) if isinstance(v, list) else v for k, v in run.items()}
