"""What a sweep point reuses or skips changes no result: the kernels loaded in the parent before
the workers fork (``experiments.sweep.point.load_kernels``), the metrics of a point without the
dataset's per-joint arrays (``driver.simulate_metrics``), and the output layout of the compiled
batches built without a per-segment loop (``driver.plan.eval_layout``)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from anguilliform import load_config, simulate
from anguilliform.driver import simulate_metrics
from anguilliform.driver.plan import eval_layout, make_plan
from anguilliform.experiments.sweep.point import load_kernels
from anguilliform.model.swimmer import Swimmer


def _layout_loop(t_out, starts, breaks):
    """The per-segment loop eval_layout had: (t, off, keep)."""
    lo = np.searchsorted(t_out, starts + 1e-12, side="right")
    hi = np.searchsorted(t_out, breaks - 1e-12, side="left")
    k = np.searchsorted(t_out, breaks)
    on_grid = np.zeros(breaks.size, dtype=bool)
    inside_k = k < t_out.size
    on_grid[inside_k] = np.abs(t_out[k[inside_k]] - breaks[inside_k]) < 1e-9
    ts, keep = [], []
    for i in range(breaks.size):
        ts.append(t_out[lo[i] : hi[i]])
        ts.append(breaks[i : i + 1])
        keep.append(np.ones(hi[i] - lo[i] + 1, dtype=bool))
        keep[-1][-1] = on_grid[i]
    off = np.concatenate([[0], np.cumsum(hi - lo + 1)])
    return np.concatenate(ts), off, np.concatenate(keep)


def _assert_layout_equal(t_out, starts, breaks, period):
    lay = eval_layout(t_out, starts, breaks, period)
    t, off, keep = _layout_loop(t_out, starts, breaks)
    assert np.array_equal(lay.t, t) and np.array_equal(lay.off, off)
    assert np.array_equal(lay.keep, keep)


@pytest.mark.parametrize(
    ("preset", "t_end"), [("control", 3.0), ("prescribed", 2.0), ("cpg", 2.0), ("turn", 2.5)]
)
def test_eval_layout_equals_the_loop_on_run_plans(preset, t_end):
    """The segments of real runs (cut at every activation switch and cycle boundary; a t_end
    off the output grid for turn)."""
    cfg = load_config(preset, {"simulation.t_end": t_end, "simulation.stop": "t_end"})
    sw = Swimmer.from_config(cfg)
    plan = make_plan(sw, None, False, 0.0, None)
    _assert_layout_equal(plan.t_out, plan.starts, plan.breaks, 1.0 / cfg.frequency)


def test_eval_layout_equals_the_loop_on_random_segments():
    """Breaks on and off the grid, several in one grid interval, segments with no grid time,
    cycle boundaries among them."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        dt = rng.choice([0.005, 0.01, 0.1])
        t_out = dt * np.arange(int(rng.integers(2, 60)))
        t_end = float(t_out[-1])
        cuts = rng.uniform(0.0, t_end, int(rng.integers(0, 30)))
        on = rng.choice(t_out[1:], int(rng.integers(0, 5)))
        period = t_end / rng.uniform(1.0, 4.0)  # a run has at least one cycle
        cycles = period * np.arange(1, int(t_end / period + 1e-9) + 1)
        breaks = np.unique(np.concatenate([cuts, on, cycles, [t_end]]))
        breaks = breaks[breaks > 1e-9]
        starts = np.concatenate([[0.0], breaks[:-1]])
        _assert_layout_equal(t_out, starts, breaks, period)


@pytest.mark.parametrize(
    ("preset", "t_end"), [("control", 3.0), ("prescribed", 2.0), ("cpg_feedback", 2.0)]
)
def test_simulate_metrics_equals_simulate(preset, t_end):
    """Every metric equal (``==``, the ratio variants too), with and without the per-joint arrays;
    the run's wall time aside."""
    cfg = load_config(preset, {"simulation.t_end": t_end, "simulation.stop": "t_end"})
    full = simulate(cfg).metrics()
    lean = simulate_metrics(cfg)
    assert full.pop("wall_time_s") > 0.0 and lean.pop("wall_time_s") > 0.0
    assert lean == full
    assert isinstance(lean["wave_speed_ratio_variants"], dict)


def test_load_kernels_reports_and_never_raises():
    assert load_kernels("control", {"simulation.t_end": 5.0}) is True
    # an invalid point is left to the point to report (its row says why)
    assert load_kernels("control", {"body.damping": -1.0}) is False
    assert load_kernels("no_such_preset", {}) is False


# In a fresh interpreter, as the CLI runs: workers fork only from a process without threads.
_FRESH = r"""
import json, sys, tempfile
from pathlib import Path
from anguilliform.experiments import _workers
from anguilliform.experiments.sweep import SweepSpec, run_sweep
from anguilliform.experiments.sweep import run as sweep_run
from anguilliform.numerics.drive import dopri5_segments

def loaded():
    return len(dopri5_segments.overloads)

def in_worker():
    with _workers.pool(1) as ex:
        (f,) = _workers.submit_all(ex, loaded, [()])
        return f.result(timeout=120)

out = {"method": _workers.start_method(), "before": in_worker()}
spec = SweepSpec(name="t", base="control", design="grid",
                 parameters={"body.damping": {"values": [40.0, 60.0]}},
                 fixed={"simulation.t_end": 1.0, "simulation.stop": "t_end"})
rows = {}
with tempfile.TemporaryDirectory() as d:
    for label in ("without", "with"):
        if label == "without":
            saved, sweep_run.load_kernels = sweep_run.load_kernels, lambda base, overrides: False
        else:
            sweep_run.load_kernels = saved
        run_sweep(spec, Path(d) / label, jobs=2, progress=False)
        lines = (Path(d) / label / "journal.jsonl").read_text().splitlines()
        rows[label] = {r["key"]: {k: v for k, v in r["metrics"].items() if k != "wall_time_s"}
                       for r in map(json.loads, lines)}
out["after"] = in_worker()
out["same"] = rows["with"] == rows["without"] and len(rows["with"]) == 2
print(json.dumps(out))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork is the Linux default")
def test_forked_workers_inherit_the_loaded_kernels_and_results_are_equal():
    """Before any run a forked worker has no dopri5 kernel loaded; after a sweep (whose parent
    loaded the first point's kernels) a newly forked worker has it without running anything. The
    sweep's metrics are equal with the kernels loaded in the parent and without."""
    env = {k: v for k, v in os.environ.items() if k != "ANGUILLIFORM_START_METHOD"}
    r = subprocess.run(
        [sys.executable, "-c", _FRESH],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
        cwd=Path(__file__).parent.parent,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["method"] == "fork"
    assert out["before"] == 0 and out["after"] >= 1
    assert out["same"]
