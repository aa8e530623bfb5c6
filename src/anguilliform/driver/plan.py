"""The plan of a run: its segments (cut at every cycle boundary and, for the muscle drive, at
every activation switching time, spec §6: no stimulus switch inside one), their stimuli, the
output grid, the start (from rest, a state or a result to restart from) and the solver
(:func:`make_plan`); and the output times of all segments in one array for the compiled batches
(:func:`eval_layout`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..model.swimmer import Swimmer
from .guards import check_initial, solver_method

if TYPE_CHECKING:
    from .result import Result

_COMPILED = ("dopri5", "rkc", "rosw", "ark4")  # the compiled integrators of ``numerics.integrate``


@dataclass
class Plan:
    """What a run integrates: the segments [starts[i], breaks[i]] (s) and their stimuli
    (n_segments, n_act), the output grid t_out (s), the start and the solver."""

    t_start: float
    y0: np.ndarray  # (n_state,) initial state
    h_prev: float  # the last step (s) of the run restarted from; 0: choose one
    prior_speeds: list[float]  # cycle speeds (m/s) of the run restarted from
    t_out: np.ndarray
    starts: np.ndarray
    breaks: np.ndarray
    stims: np.ndarray
    atol: np.ndarray  # (n_state,)
    method: str
    diag_method: str  # the solve_ivp method of a failure's diagnosis


def make_plan(
    sw: Swimmer, initial_state: np.ndarray | None, reference: bool, t_start: float,
    initial: Result | None,
) -> Plan:  # fmt: skip
    """The segments, output grid and solver of a run from ``initial_state`` or ``initial``."""
    sim = sw.config.simulation
    t_end = sim.t_end
    h_prev = 0.0
    prior_speeds: list[float] = []
    if initial is not None:
        if initial_state is not None:
            raise ValueError("give initial_state or initial (a result to restart from), not both")
        initial_state = sw.layout.from_dataset(initial.dataset)
        t_start = float(initial.dataset["time"].values[-1])
        h_prev = float(initial.dataset.attrs.get("last_step_s", 0.0))
        prior = initial.dataset.attrs.get("cycle_speeds_m_per_s", [])
        prior_speeds = [float(v) for v in np.atleast_1d(prior)]
    y = sw.initial_state() if initial_state is None else np.array(initial_state, dtype=float)
    if y.shape != (sw.n_state,):
        raise ValueError(f"initial_state has shape {y.shape}: expected ({sw.n_state},)")
    if not 0.0 <= t_start < t_end:
        raise ValueError(f"t_start = {t_start}: must be in [0, simulation.t_end = {t_end})")
    n_out = int(math.floor((t_end - t_start) / sim.output_interval + 1e-9))
    t_out = t_start + sim.output_interval * np.arange(n_out + 1)
    if t_end - t_out[-1] > 1e-9:
        t_out = np.append(t_out, t_end)
    breaks = segment_breaks(sw, t_end, t_start)
    starts = np.concatenate([[t_start], breaks[:-1]])
    if sw.n_act:
        stims = sw.activation.stimulus(0.5 * (starts + breaks)).reshape(breaks.size, -1)
    else:
        stims = np.zeros((breaks.size, 0))
    check_initial(sw, t_start, y, sw.rhs_segment(stims[0]))
    atol = sw.atol_vector()
    method = solver_method(sw, t_start)
    if reference and method in _COMPILED:
        method = "DOP853"
    diag_method = "RK45" if method in _COMPILED else method
    return Plan(t_start, y, h_prev, prior_speeds, t_out, starts, breaks, stims, atol, method,
                 diag_method)  # fmt: skip


def segment_breaks(sw: Swimmer, t_end: float, t_start: float = 0.0) -> np.ndarray:
    """Segment ends (s) in (t_start, t_end]: cycle boundaries and prescribed switching times."""
    period = 1.0 / sw.config.frequency
    cycles = period * np.arange(1, int(math.floor(t_end / period + 1e-9)) + 1)
    pts = [cycles]
    if sw.n_act and not sw.cpg:  # the CPG's switches are state-dependent: found by step control
        pts.append(sw.activation.switch_times(t_end))
    t = np.unique(np.concatenate([*pts, [t_end]]))
    t = t[(t > t_start + 1e-12) & (t <= t_end)]
    keep = np.concatenate([np.diff(t) > 1e-9, [True]])  # drop near-duplicates, keep t_end
    return t[keep]


@dataclass
class EvalLayout:
    """The output times of all segments in one array: segment i's are
    ``t[off[i] : off[i + 1]]``, the grid times strictly inside it and then its end breaks[i];
    ``keep`` (len(t),) marks the samples the result stores (the end only if on the grid);
    ``stop[i]`` is one past the first cycle boundary at or after segment i (or the number of
    segments): where a compiled batch of segments ends, so the cycle's speed can be recorded."""

    t: np.ndarray
    off: np.ndarray
    keep: np.ndarray
    stop: np.ndarray


def eval_layout(
    t_out: np.ndarray, starts: np.ndarray, breaks: np.ndarray, period: float
) -> EvalLayout:
    """The :class:`EvalLayout` of segments [starts[i], breaks[i]] (s) on the output grid t_out (s),
    with the cycle boundaries at the multiples of ``period`` (s)."""
    lo = np.searchsorted(t_out, starts + 1e-12, side="right")
    hi = np.searchsorted(t_out, breaks - 1e-12, side="left")
    k = np.searchsorted(t_out, breaks)
    on_grid = np.zeros(breaks.size, dtype=bool)
    inside_k = k < t_out.size
    on_grid[inside_k] = np.abs(t_out[k[inside_k]] - breaks[inside_k]) < 1e-9
    count = hi - lo + 1  # segment i: its grid times lo[i] .. hi[i]-1, then breaks[i]
    off = np.concatenate([[0], np.cumsum(count)])
    seg = np.repeat(np.arange(breaks.size), count)
    j = np.arange(int(off[-1])) - off[seg]  # the position inside the segment
    inside = j < (hi - lo)[seg]
    t = np.where(inside, t_out[np.minimum(lo[seg] + j, t_out.size - 1)], breaks[seg])
    keep = inside | on_grid[seg]
    cycle = np.flatnonzero(np.abs(breaks / period - np.round(breaks / period)) < 1e-9)
    nxt = np.searchsorted(cycle, np.arange(breaks.size))
    stop = np.where(nxt < cycle.size, cycle[np.minimum(nxt, cycle.size - 1)] + 1, breaks.size)
    return EvalLayout(t, off, keep, stop)
