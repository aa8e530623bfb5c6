"""Runs in Navier-Stokes water (fluid.model = "navier_stokes") as every run: the grid's up-front
checks, restarts carrying the flow state, interrupts, the wake's plots and the momentum and
energy budgets (docs/fluid.md, "Navier-Stokes water")."""

import numpy as np
import pytest

from anguilliform.config import load_config
from anguilliform.driver import coupled_checks
from anguilliform.driver.coupled import flow_grid

COARSE = {
    "fluid.model": "navier_stokes",
    "drive.kind": "prescribed",
    "fluid.viscosity": 0.05,
    "fluid.cells_per_length": 32,
    "fluid.box_length": 3.0,
    "fluid.box_width": 1.5,
    "fluid.lattice_viscosity": 0.005,
    "fluid.flow_output_interval": 0.02,
    "simulation.output_interval": 0.01,
}


def test_an_under_resolved_tail_is_refused_naming_the_allowed_range():
    """The tail's half-width (2.19 mm at the last link's midpoint) must span 1/4 cell: 16 cells
    per 0.21 m give 0.17 cells; the bound is ceil(0.25 * 0.21 / 0.00219) = 24."""
    g = flow_grid(load_config("control", {**COARSE, "fluid.cells_per_length": 24}))
    assert g.nx == 72
    with pytest.raises(
        ValueError, match=r"^fluid\.cells_per_length = 16: .* 0\.17 cells, .*>= 24$"
    ):
        flow_grid(load_config("control", {**COARSE, "fluid.cells_per_length": 16}))


def test_a_grid_too_large_for_the_memory_is_refused_before_any_work(monkeypatch):
    cfg = load_config("control", COARSE)
    g = flow_grid(cfg)
    need = coupled_checks.flow_bytes(cfg, g.nx, g.ny, g.dt)
    # populations (2 buffers + the sub-iterations' copy) alone are 27 doubles per cell
    assert need > 27 * 8 * g.nx * g.ny
    monkeypatch.setattr(coupled_checks, "available_memory", lambda: int(2.1 * need))
    flow_grid(cfg)
    monkeypatch.setattr(coupled_checks, "available_memory", lambda: int(1.9 * need))
    with pytest.raises(ValueError, match=r"^fluid\.cells_per_length = 32: .*<= 3[01] \(") as err:
        flow_grid(cfg)
    assert "\n" not in str(err.value)
    from anguilliform import simulate

    with pytest.raises(ValueError, match="GB available"):
        simulate(cfg)


def _coupled(**over):
    pytest.importorskip("lbmpy", reason="the cfd extra (lbmpy) is not installed")
    return load_config("control", {**COARSE, **over})


def test_a_restarted_run_equals_the_uninterrupted_one(tmp_path):
    """Split at t1 = 0.034 s (8 flow steps) and continued from the result file to 0.069 s, the
    run takes the same steps bit for bit: every state it carries is in the file (populations,
    chain state, the coupling's lagged accelerations, window, clock, integrator step)."""
    from anguilliform import open_result, simulate
    from anguilliform.driver.coupled_run import simulate_navier_stokes

    cfg = _coupled()
    dt = flow_grid(cfg).dt
    t1, t2 = 8.2 * dt, 16.2 * dt
    full = simulate_navier_stokes(cfg, t_end=t2, handle_signals=False).dataset
    simulate_navier_stokes(cfg, t_end=t1, output=tmp_path / "a.nc", handle_signals=False)
    first = open_result(tmp_path / "a.nc")
    assert first.dataset.attrs["flow_outer_steps"] == 8
    second = simulate_navier_stokes(cfg, t_end=t2, initial=first, handle_signals=False).dataset
    tail = full.sel(time=slice(float(second.time[0]) - 1e-12, None))
    assert second.time.size == tail.time.size >= 5
    for var in ("x", "y", "phi", "vx", "hydro_force_y", "power_to_water"):
        np.testing.assert_array_equal(second[var].values, tail[var].values, err_msg=var)
    np.testing.assert_array_equal(second.flow_populations.values, full.flow_populations.values)
    n = second.flow_time.size
    assert n >= 2
    np.testing.assert_array_equal(second.flow_time.values, full.flow_time.values[-n:])
    np.testing.assert_array_equal(second.vorticity.values, full.vorticity.values[-n:])
    simulate(load_config("prescribed", {"simulation.t_end": 1.0}), output=tmp_path / "r.nc")
    with pytest.raises(ValueError, match=r"^initial: the result has no flow state"):
        simulate(cfg, initial=open_result(tmp_path / "r.nc"))


def test_an_interrupt_keeps_the_samples_and_the_restart_state(tmp_path, monkeypatch):
    """SIGINT during the 4th flow step: the run stops after it, writes what it has (samples and
    flow state) and raises SimulationInterrupted; the file restarts."""
    import os
    import signal

    from anguilliform import open_result
    from anguilliform.driver.coupled import CoupledRun
    from anguilliform.driver.coupled_run import simulate_navier_stokes
    from anguilliform.driver.errors import SimulationInterrupted

    cfg = _coupled(**{"simulation.output_interval": 0.001})
    step, calls = CoupledRun.step, []

    def step_and_signal(self):
        calls.append(1)
        if len(calls) == 4:
            os.kill(os.getpid(), signal.SIGINT)
        step(self)

    monkeypatch.setattr(CoupledRun, "step", step_and_signal)
    with pytest.raises(SimulationInterrupted, match="interrupted by SIGINT") as err:
        simulate_navier_stokes(cfg, t_end=0.2, output=tmp_path / "i.nc")
    assert len(calls) == 4
    ds = open_result(tmp_path / "i.nc").dataset
    assert ds.time.size == 5 and ds.attrs["flow_outer_steps"] == 4
    np.testing.assert_array_equal(ds.coupling_state.values, err.value.partial.dataset.state_final)
    monkeypatch.setattr(CoupledRun, "step", step)
    more = simulate_navier_stokes(cfg, t_end=6.5 * flow_grid(cfg).dt, initial=open_result(
        tmp_path / "i.nc"), handle_signals=False).dataset  # fmt: skip
    assert more.attrs["flow_outer_steps"] == 6
