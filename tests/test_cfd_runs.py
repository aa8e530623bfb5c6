"""Runs in Navier-Stokes water (fluid.model = "navier_stokes") as every run: the grid's up-front
checks, restarts carrying the flow state, interrupts, the wake's plots and the momentum and
energy budgets (docs/fluid.md, "Navier-Stokes water")."""

import numpy as np
import pytest

from anguilliform.config import load_config
from anguilliform.driver import coupled_checks
from anguilliform.driver.coupled import flow_grid, run_grid

from ._flows import COARSE as COARSE_FLOW
from ._flows import start_shear_wave

COARSE = {**COARSE_FLOW, "drive.kind": "prescribed"}  # the prescribed swimmer on the coarse grid


def test_an_under_resolved_tail_is_refused_naming_the_allowed_range():
    """The tail's half-width (2.19 mm at the last link's midpoint) must span 1/5 cell: 16 cells
    per 0.21 m give 0.17 cells; the bound is ceil(0.2 * 0.21 / 0.00219) = 20."""
    g = flow_grid(load_config("control", {**COARSE, "fluid.cells_per_length": 20}))
    assert g.nx == 60
    with pytest.raises(
        ValueError, match=r"^fluid\.cells_per_length = 16: .* 0\.17 cells, .*>= 20$"
    ):
        flow_grid(load_config("control", {**COARSE, "fluid.cells_per_length": 16}))


def test_a_box_too_short_for_the_body_and_its_sponges_is_refused():
    """The body (1 l) centred at 0.6 of the box must clear the 0.25 l sponges at both ends:
    0.4 L >= 0.75 l, so box_length >= 1.875."""
    flow_grid(load_config("control", {**COARSE, "fluid.box_length": 1.9}))
    with pytest.raises(ValueError, match=r"^fluid\.box_length = 1\.8: .*box_length >= 1\.88$"):
        flow_grid(load_config("control", {**COARSE, "fluid.box_length": 1.8}))


@pytest.mark.parametrize("cells", [32, 64])
def test_the_default_waters_step_is_refused_before_any_work(cells):
    """Water's viscosity at ν_lat = 0.02 (the model's defaults) makes the flow step 0.86 s at 32
    cells and 0.22 s at 64: a tail beating 0.05 l at 1 Hz would move 2π f A l dt/dx = 8.7 and 4.3
    cells per step, over the Mach check's 0.2; the allowed ν_lat scales by 0.2 over that."""
    over = {"fluid.model": "navier_stokes", "fluid.cells_per_length": cells}
    cfg = load_config("control", over)
    dx = cfg.body.length / cells
    dt = 0.02 * dx * dx / 1e-6
    speed = 2 * np.pi * 0.05 * 0.21 * dt / dx
    assert speed > 4
    flow_grid(cfg)  # the grid alone is fine; its step is not, for a beating body
    with pytest.raises(
        ValueError, match=r"^fluid\.lattice_viscosity = 0\.02: .*<= ([0-9.e-]+) "
    ) as err:
        run_grid(cfg)
    top = float(str(err.value).split("<= ")[1].split()[0])
    assert top == pytest.approx(0.02 * 0.2 / speed, rel=2e-3)
    run_grid(load_config("control", {**over, "fluid.lattice_viscosity": 0.99 * top}))


def test_the_study_settings_pass_the_step_check_at_every_frequency_of_its_sweep():
    """The fluid study's coarsest grid (24 cells) and fastest drive (3 Hz) run (docs/three_fluids):
    the step check must not refuse them."""
    from anguilliform.experiments.ns_study import FREQUENCIES

    for f in FREQUENCIES:
        run_grid(load_config("control", {**COARSE, "fluid.cells_per_length": 24,
                                          "drive.kind": "muscle", "activation.frequency": f}))  # fmt: skip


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
    """Split at t1 = 0.026 s (6 flow steps) and continued from the result file to 0.052 s, the
    run takes the same steps bit for bit: every state it carries is in the file (populations,
    chain state, the coupling's lagged accelerations, window, clock, integrator step)."""
    from anguilliform import open_result, simulate
    from anguilliform.driver.coupled_run import simulate_navier_stokes

    cfg = _coupled(**{"fluid.flow_output_interval": 0.008})
    dt = flow_grid(cfg).dt
    t1, t2 = 6 * dt, 12 * dt
    full = simulate_navier_stokes(cfg, t_end=t2, handle_signals=False).dataset
    simulate_navier_stokes(cfg, t_end=t1, output=tmp_path / "a.nc", handle_signals=False)
    first = open_result(tmp_path / "a.nc")
    assert first.dataset.attrs["flow_outer_steps"] == 6
    second = simulate_navier_stokes(cfg, t_end=t2, initial=first, handle_signals=False).dataset
    tail = full.sel(time=slice(float(second.time[0]) - 1e-12, None))
    assert second.time.size == tail.time.size >= 4
    sampled = [v for v in full.data_vars if full[v].dims[:1] == ("time",)]
    assert {"hydro_force_x", "hydro_torque", "power_to_water", "viscous_dissipation"} <= set(
        sampled
    )
    for var in sampled:
        np.testing.assert_array_equal(second[var].values, tail[var].values, err_msg=var)
    np.testing.assert_array_equal(second.flow_populations.values, full.flow_populations.values)
    n = second.flow_time.size
    assert n >= 2
    np.testing.assert_array_equal(second.flow_time.values, full.flow_time.values[-n:])
    for var in [v for v in full.data_vars if full[v].dims[:1] == ("flow_time",)]:
        np.testing.assert_array_equal(second[var].values, full[var].values[-n:], err_msg=var)
    for other in (
        {"fluid.cells_per_length": 24},
        {"fluid.density": 2000.0, "fluid.viscosity": 0.1},
    ):
        with pytest.raises(ValueError, match=r"^initial: the result's flow grid"):
            simulate_navier_stokes(_coupled(**{"fluid.flow_output_interval": 0.008, **other}),
                                   t_end=t2, initial=first, handle_signals=False)  # fmt: skip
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
    # a job started in the background may inherit SIGINT ignored: the run then leaves it ignored
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(SimulationInterrupted, match="interrupted by SIGINT") as err:
            simulate_navier_stokes(cfg, t_end=0.2, output=tmp_path / "i.nc")
    finally:
        signal.signal(signal.SIGINT, old)
    assert len(calls) == 4
    ds = open_result(tmp_path / "i.nc").dataset
    assert ds.time.size == 5 and ds.attrs["flow_outer_steps"] == 4
    np.testing.assert_array_equal(ds.coupling_state.values, err.value.partial.dataset.state_final)
    monkeypatch.setattr(CoupledRun, "step", step)
    more = simulate_navier_stokes(cfg, t_end=6 * flow_grid(cfg).dt, initial=open_result(
        tmp_path / "i.nc"), handle_signals=False).dataset  # fmt: skip
    assert more.attrs["flow_outer_steps"] == 6


def test_viscous_dissipation_is_the_shear_waves_loss_of_kinetic_energy():
    """A decaying shear wave u = U sin(2 pi y / L) at the runs' tau = 0.515: once the start from
    equilibrium populations has relaxed, the kinetic energy each step loses equals the
    dissipation 2 rho nu S:S from the non-equilibrium stress to 0.1 % (measured 2e-4)."""
    pytest.importorskip("lbmpy", reason="the cfd extra (lbmpy) is not installed")
    from anguilliform.driver.coupled_budget import pulled, viscous_dissipation
    from anguilliform.model.flow import C, Lattice

    def ke(f):
        return 0.5 * float(np.sum(((f @ C) ** 2).sum(-1) / f.sum(-1)))

    n, tau = 64, 0.515
    lat = Lattice(n, n, tau)
    start_shear_wave(lat, 0.01)
    for _ in range(250):
        lat.step()
    f0 = lat.f.copy()
    lat.step()
    loss = ke(f0[1:-1, 1:-1]) - ke(lat.f[1:-1, 1:-1])
    assert loss > 0
    assert viscous_dissipation(pulled(f0), tau) == pytest.approx(loss, rel=1e-3)


def test_the_collision_changes_the_kinetic_energy_by_the_object_forces_work():
    """Per cell the engine's collision removes the momentum F and conserves mass, so the water's
    kinetic energy changes in it by -F . u_bar, u_bar = (m_post + F / 2) / rho, exactly: the
    basis of the budgets' work, boundary and sponge terms (a disc moving through still water)."""
    pytest.importorskip("lbmpy", reason="the cfd extra (lbmpy) is not installed")
    from anguilliform.driver.coupled_budget import pulled
    from anguilliform.model.flow import C, Lattice, psm_weight

    lat = Lattice(48, 32, 0.515)
    x, y = np.meshgrid(np.arange(50) - 0.5, np.arange(34) - 0.5, indexing="ij")
    eps = np.clip(0.5 - (np.hypot(x - 20, y - 16) - 5), 0, 1)
    lat.B[...] = psm_weight(eps, lat.tau)
    lat.ub[..., 1] = np.where(eps > 0, 0.02, 0.0)
    for _ in range(5):
        f0 = lat.f.copy()
        lat.step()
    fp, f, F = pulled(f0), lat.f[1:-1, 1:-1], lat.F[1:-1, 1:-1]
    np.testing.assert_allclose(fp @ C - f @ C, F, rtol=0, atol=1e-15)  # momentum removed: F
    ubar = (f @ C + 0.5 * F) / f.sum(-1)[..., None]
    kin = lambda g: 0.5 * np.sum(((g @ C) ** 2).sum(-1) / g.sum(-1))
    work = -float(np.sum(F * ubar))
    assert abs(work) > 1e-4
    assert kin(f) - kin(fp) == pytest.approx(work, rel=1e-10)


def test_the_coupled_runs_budgets_close():
    """Prescribed swimmer, 32 cells, 0.43 s from rest (100 flow steps), 6 passes, the default
    kernel (solid collision 2).
    The water: the work of the body's cells on the water = its kinetic energy change + viscous
    (the water's and the body's cells') + boundary dissipation + the sponge's removal + R, R the
    lattice's non-hydrodynamic loss, in [0, 0.13] of the work (measured 0.080; dropping the
    water's viscous dissipation gives 0.162, the interior's 0.088). The link loads' work on the water (chain side,
    over the links' displacements) equals the cells' (at the end-of-step body velocities) to 3 %
    (measured 1.6 %: the split's time discretisation). The body: the joints' moments' work on the
    links = the body's kinetic energy change + the work on the water to 1 % (measured 9.6e-4;
    dropping the kinetic energy gives 13 %). The whole chain: the drive's
    work less the elastic storage, the body's damping, both kinetic energies and the water's
    dissipations is in [0, 0.08] of it (measured 0.042, R plus R_body; dropping the water's
    viscous dissipation gives 0.096). Momentum: body + water + sponge impulse to
    15 % of the momentum exchanged (measured 6.6 %), the sponge's share over 15 % of the water's
    change (dropping it fails)."""
    from anguilliform.analysis.navier_stokes import budgets
    from anguilliform.driver.coupled_run import simulate_navier_stokes

    cfg = _coupled()
    ds = simulate_navier_stokes(cfg, t_end=100 * flow_grid(cfg).dt, handle_signals=False).dataset
    b = budgets(ds, cfg)
    w, wa = b["work_to_water"], b["active_work"]
    assert w > 0 and b["water_kinetic_energy_change"] > 0
    assert b["viscous_dissipation"] > 0.03 * w and b["boundary_dissipation"] > 0
    assert b["interior_dissipation"] > 0  # solid collision 2 relaxes the outline's stress
    assert b["sponge_energy"] >= 0 and b["body_damping"] > 0
    assert 0.0 <= b["energy_residual_fraction"] <= 0.13
    assert b["work_to_water_chain"] == pytest.approx(w, rel=0.03)
    assert abs(b["body_energy_residual_fraction"]) <= 0.01
    assert b["body_kinetic_energy_change"] > 0.1 * b["internal_work"]
    assert 0.0 <= b["total_energy_residual"] <= 0.08 * wa
    assert b["momentum_residual_fraction"] < 0.15
    assert abs(b["sponge_impulse_x"]) > 0.15 * abs(b["water_momentum_change_x"])


def test_plot_vorticity_and_animate_draw_the_wake(tmp_path):
    """``plot --vorticity`` writes the wake's figure (vorticity panels with the body outline);
    ``animate`` of the run draws the vorticity under the body (its frames differ from those of
    the same run without the flow snapshots); both refuse nothing of a navier_stokes run, and
    ``plot --vorticity`` of another run is one line naming what is missing."""
    from typer.testing import CliRunner

    from anguilliform import Result, open_result, simulate
    from anguilliform.cli import app
    from anguilliform.driver.coupled_run import simulate_navier_stokes
    from anguilliform.viz.animation import _rendered

    cfg = _coupled(**{"fluid.flow_output_interval": 0.005})
    res = simulate_navier_stokes(cfg, t_end=0.05, output=tmp_path / "w.nc", handle_signals=False)
    ds = res.dataset
    assert ds.flow_velocity_x.attrs["units"] == "m s-1" and ds.flow_velocity_y.shape == (
        ds.sizes["flow_time"], ds.sizes["flow_x"], ds.sizes["flow_y"])  # fmt: skip
    assert float(np.abs(ds.flow_velocity_y).max()) > 0
    runner = CliRunner()
    out = runner.invoke(app, ["plot", str(tmp_path / "w.nc"), "--vorticity", "-o",
                              str(tmp_path / "w.png")])  # fmt: skip
    assert out.exit_code == 0, out.output
    assert (tmp_path / "w.png").stat().st_size > 10_000
    out = runner.invoke(app, ["animate", str(tmp_path / "w.nc"), "-o", str(tmp_path / "w.gif"),
                              "--every", "4"])  # fmt: skip
    assert out.exit_code == 0 and (tmp_path / "w.gif").exists(), out.output
    with_wake = next(_rendered(open_result(tmp_path / "w.nc"), 4, 3.0, None)).copy()
    full = open_result(tmp_path / "w.nc")
    bare = Result(full.dataset.drop_vars("vorticity"), full.config)
    assert not np.array_equal(with_wake, next(_rendered(bare, 4, 3.0, None)))
    simulate(load_config("prescribed", {"simulation.t_end": 1.0}), output=tmp_path / "r.nc")
    out = runner.invoke(app, ["plot", str(tmp_path / "r.nc"), "--vorticity"])
    assert out.exit_code != 0 and "has no vorticity" in out.output


def test_cli_refuses_an_under_resolved_flow_grid_in_one_line(tmp_path):
    """The grid check runs before any work: exit 2, one line naming the parameter and its range,
    nothing written."""
    pytest.importorskip("lbmpy", reason="the cfd extra (lbmpy) is not installed")
    from typer.testing import CliRunner

    from anguilliform.cli import app

    out = tmp_path / "x.nc"
    r = CliRunner().invoke(app, ["run", "control", "--set", "fluid.model=navier_stokes",
                                 "--set", "fluid.cells_per_length=10", "-o", str(out)])  # fmt: skip
    assert r.exit_code == 2, r.output
    text = " ".join(r.output.split())
    assert "fluid.cells_per_length = 10" in text and "cells_per_length >= 20" in text
    assert "Traceback" not in r.output and not out.exists()


def test_the_saved_loads_and_power_are_their_means_over_each_output_interval():
    """The flow's per-link loads are noisy from flow step to flow step (cells turning solid or
    fluid), so a sample is their mean over the output interval ending there: run with a sample
    every flow step and every third one (the same steps: sampling does not touch the run), each
    sample of the second is the mean of the first's three to 1e-12, for the loads and the power,
    and so their time integrals are the impulse and the work of every step's loads."""
    from anguilliform.driver.coupled_run import simulate_navier_stokes

    cfg = _coupled(**{"drive.kind": "prescribed"})
    dt = flow_grid(cfg).dt
    every = simulate_navier_stokes(
        cfg.replace("simulation.output_interval", dt), t_end=12 * dt, handle_signals=False
    ).dataset
    third = simulate_navier_stokes(
        cfg.replace("simulation.output_interval", 3 * dt), t_end=12 * dt, handle_signals=False
    ).dataset
    assert every.time.size == 13 and third.time.size == 5
    np.testing.assert_allclose(third.time.values, every.time.values[::3], rtol=0, atol=1e-12)
    for name in ("hydro_force_x", "hydro_force_y", "hydro_torque", "power_to_water"):
        fine, coarse = every[name].values, third[name].values
        means = np.stack([fine[1 + 3 * k : 4 + 3 * k].mean(axis=0) for k in range(4)])
        scale = np.abs(fine).max()
        assert scale > 0
        np.testing.assert_allclose(coarse[1:], means, rtol=0, atol=1e-12 * scale)
        assert not np.allclose(coarse[1:], fine[3::3], rtol=0, atol=1e-3 * scale)  # not samples
