"""The run while it integrates (:class:`RunState`): its swimmer, plan and interrupt flag, the
samples so far, solver statistics, cycle speeds and how it ended; it records the segments the
loops hand it (finished, in batches, or failed: then diagnosed) and checks every cycle boundary
for ``stop = "steady"``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import FAILED, FINISHED, INTERRUPTED, STEP_CAP, SimulationError
from .guards import diagnose

if TYPE_CHECKING:
    from ..model.swimmer import Swimmer
    from .plan import EvalLayout, Plan
    from .segments import Segment
    from .signals import Signals


@dataclass
class RunState:
    """The integration of ``plan`` so far: samples, solver statistics, cycle speeds and how it
    ended (``status``, ``error``)."""

    sw: Swimmer
    plan: Plan
    signals: Signals  # the interrupt flag (``signals.signum``)
    t0: float  # start of the next segment (s)
    y: np.ndarray  # state at t0
    h_prev: float  # last step (s)
    speeds: list[float]  # mean speed of every finished cycle (m/s)
    com_cycles: list[np.ndarray] = field(default_factory=list)  # centre of mass per boundary (m)
    ts: list[np.ndarray] = field(default_factory=list)
    ys: list[np.ndarray] = field(default_factory=list)
    stats: dict[str, int] = field(
        default_factory=lambda: {"nfev": 0, "njev": 0, "nlu": 0, "segments": 0}
    )
    steady: bool = False
    status: int = FINISHED
    error: SimulationError | None = None

    @classmethod
    def start(cls, sw: Swimmer, plan: Plan, signals: Signals) -> RunState:
        """The run at the start of ``plan``: its first sample is the initial state."""
        run = cls(sw, plan, signals, plan.t_start, plan.y0, plan.h_prev, list(plan.prior_speeds))
        run.com_cycles.append(run.com(plan.y0))
        run.ts.append(np.array([plan.t_start]))
        run.ys.append(plan.y0[:, None])
        return run

    @property
    def interrupted(self) -> bool:
        """Whether SIGINT or SIGTERM arrived (the loops then stop at the next check)."""
        return bool(self.signals.signum)

    def stop_interrupted(self) -> None:
        """End the run at an interrupt seen between segments."""
        self.status = INTERRUPTED

    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """The samples so far: times T (n_t,) s and states Y (n_state, n_t)."""
        return np.concatenate(self.ts), np.concatenate(self.ys, axis=1)

    def count(self, seg: Segment) -> None:
        """Add one integrated segment's solver counts; its last step is the next one's first."""
        self.h_prev = seg.h_last
        for key, n in (("nfev", seg.nfev), ("njev", seg.njev), ("nlu", seg.nlu), ("segments", 1)):
            self.stats[key] += n

    def keep_segment(self, seg: Segment, t1: float, n_inside: int) -> None:
        """Store a finished segment ending at t1 (s): its ``n_inside`` grid samples inside and
        its end if on the output grid; the run continues from its last state."""
        t_out = self.plan.t_out
        self.y = seg.y[:, -1].copy()
        k = np.searchsorted(t_out, t1)
        n_keep = n_inside + int(k < t_out.size and abs(t_out[k] - t1) < 1e-9)
        self.ts.append(seg.t[:n_keep])
        self.ys.append(seg.y[:, :n_keep])
        self.t0 = float(t1)

    def keep_batch(self, lay: EvalLayout, Y_out: np.ndarray, base: int, i0: int, i1: int) -> None:
        """Store the finished segments i0 .. i1-1 of a compiled batch (their samples on the
        output grid, the columns of Y_out from index ``base`` of ``lay``), their count, the state
        and time at the end of the last."""
        a, b = int(lay.off[i0]), int(lay.off[i1])
        keep = lay.keep[a:b]
        self.ts.append(lay.t[a:b][keep])
        # C order, as the per-segment loop's samples: the dataset's sums over links (centre of
        # mass, energies) then add in the same order, bit for bit (a boolean index gives F order)
        self.ys.append(np.ascontiguousarray(Y_out[:, a - base : b - base][:, keep]))
        self.stats["segments"] += i1 - i0
        self.y = Y_out[:, b - 1 - base].copy()
        self.t0 = float(self.plan.breaks[i1 - 1])

    def fail(self, seg: Segment, i: int, n_inside: int, fun: Callable | None = None) -> None:
        """Record the failed segment i, run.t0 -> breaks[i]: its error (diagnosed with ``fun``,
        default the compiled right-hand side, when not a step cap or an interrupt) and its good
        samples among the ``n_inside`` grid samples inside it."""
        good = np.isfinite(seg.y).all(axis=0)
        if seg.status in (STEP_CAP, INTERRUPTED):
            self.status = seg.status
            self.error = SimulationError(seg.message, float(seg.t_stop), "solver steps", None)
        else:
            self.status = FAILED
            fun = fun or self.sw.rhs_segment(self.plan.stims[i])
            t1 = self.plan.breaks[i]
            self.error = diagnose(self.sw, fun, self.plan.diag_method, self.t0, t1, self.y, seg,
                                  good, self.signals)  # fmt: skip
            if self.interrupted:  # the signal came while diagnosing: it is an interrupt
                self.status = INTERRUPTED
        n_ok = int(np.argmin(good)) if not good.all() else seg.t.size
        n_ok = min(n_ok, n_inside)
        self.ts.append(seg.t[:n_ok])
        self.ys.append(seg.y[:, :n_ok])

    def cycle_end(self, t: float) -> bool:
        """At a cycle boundary t (s), record the cycle's mean speed (m/s); True when stop='steady'
        and the last two cycles' speeds agree within ``simulation.steady_tolerance`` (relative)."""
        sim = self.sw.config.simulation
        period = 1.0 / self.sw.config.frequency
        if abs(t / period - round(t / period)) >= 1e-9:  # not a cycle boundary
            return False
        self.com_cycles.append(self.com(self.y))
        self.speeds.append(float(np.hypot(*(self.com_cycles[-1] - self.com_cycles[-2]))) / period)
        if sim.stop == "steady" and len(self.speeds) >= 3:
            v1, v2 = self.speeds[-2], self.speeds[-1]
            if abs(v2 - v1) <= sim.steady_tolerance * abs(v2):
                self.steady = True
                return True
        return False

    def com(self, y: np.ndarray) -> np.ndarray:
        """Centre of mass (m), shape (2,), of the state y."""
        x, yy, _, _ = self.sw.kinematics(y)
        m = self.sw.mass
        return np.array([np.sum(m * x), np.sum(m * yy)]) / m.sum()

    def attributes(self, wall: float) -> dict[str, Any]:
        """The run's ending and solver statistics as dataset attributes (``wall``: its wall
        time, s)."""
        return {
            "status": self.status,
            "message": str(self.error) if self.error else "simulation finished",
            "method": self.plan.method,
            "rtol": self.sw.config.simulation.rtol,  # the tolerances the run used (its method's)
            "atol": self.sw.config.simulation.atol,
            "nfev": self.stats["nfev"],
            "njev": self.stats["njev"],
            "nlu": self.stats["nlu"],
            "n_segments": self.stats["segments"],
            "wall_time_s": wall,
            "steady_reached": int(self.steady),
            "cycle_speeds_m_per_s": np.asarray(self.speeds, dtype=float),
            "last_step_s": float(self.h_prev),  # the step a continuation starts with (s)
            "t_start_s": float(self.plan.t_start),
        }
