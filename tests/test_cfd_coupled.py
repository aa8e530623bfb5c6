"""The swimmer two-way coupled to the lbmpy flow (fluid.model = "navier_stokes"): short runs of
both drives on a coarse grid; the run's dataset (per-link forces, power, vorticity with CF
attributes); the coupling's need for its stabilisation (docs/fluid.md, "Navier-Stokes water")."""

import numpy as np
import pytest

from anguilliform.config import load_config

pytest.importorskip("lbmpy", reason="the cfd extra (lbmpy) is not installed")

from anguilliform.driver.coupled import CoupledRun
from anguilliform.driver.coupled_run import simulate_navier_stokes
from anguilliform.driver.errors import SimulationError

from ._flows import COARSE


@pytest.mark.parametrize(
    ("drive", "t_end"),
    [("prescribed", 0.06), pytest.param("muscle", 0.3, marks=pytest.mark.slow)],
)
def test_short_coupled_run_of_both_drives(drive, t_end, tmp_path):
    """(The muscles start from rest: their calcium takes a few tenths of a second to bend.)"""
    cfg = load_config("control", {**COARSE, "drive.kind": drive})
    out = tmp_path / "ns.nc"
    res = simulate_navier_stokes(cfg, output=out, t_end=t_end)
    ds = res.dataset
    assert ds.time.size >= 6
    for name in ("hydro_force_x", "hydro_force_y", "hydro_torque", "power_to_water"):
        assert np.all(np.isfinite(ds[name].values)), name
        assert ds[name].attrs["units"]
    assert ds.vorticity.attrs["units"] == "s-1" and ds.flow_x.attrs["axis"] == "X"
    assert 0 < ds.attrs["cpu_time"] and 0 < ds.attrs["wall_time_s"] == res.wall_time
    assert ds.vorticity.shape[0] == ds.flow_time.size >= 2
    # the body moves and the water resists it: the flow does net negative work on the body
    assert float(np.abs(ds.vy).max()) > 1e-4
    assert float(ds.power_to_water[1:].mean()) > 0
    assert out.exists()


@pytest.mark.slow
def test_the_coupling_needs_its_stabilisation():
    """At density ratio 1 the explicit coupling without the added-mass estimate diverges within a
    few flow steps; with it, the same steps stay bounded (the lateral speeds of the resistive
    run's order)."""
    base = {
        **COARSE,
        "drive.kind": "prescribed",
        "simulation.t_end": 1.0,
        "fluid.coupling_iterations": 1,
    }
    bare = CoupledRun(load_config("control", {**base, "fluid.stabilising_mass": 0.0}))
    stab = CoupledRun(load_config("control", base))
    with pytest.raises(SimulationError, match="body speed"):
        for _ in range(60):
            bare.step()
    for _ in range(60):
        stab.step()
    assert np.abs(stab.velocities()[:2]).max() < 0.05


@pytest.mark.slow
def test_two_estimates_agree_to_10_percent_in_peak_speed_and_power_by_0_9_s():
    """The stabilising estimate I should cancel at convergence of the sub-iterations. Checked
    only in part: on one grid (32 cells), over one run to 0.9 s, two estimates (0.5 and 1 x)
    give the same largest lateral link speed and mean power to the water after 0.5 s to 10 %
    (the explicit scheme, one pass, differs by a factor of 35 in power at 64 cells,
    docs/fluid.md). Not a proof of independence: other times, grids and metrics are not
    checked, and the last pass's residual is not zero."""
    runs = {}
    for m in (0.5, 1.0):
        cfg = load_config("control", {**COARSE, "drive.kind": "prescribed",
                                      "fluid.stabilising_mass": m})  # fmt: skip
        ds = simulate_navier_stokes(cfg, t_end=0.9, handle_signals=False).dataset
        late = ds.time.values > 0.5
        runs[m] = (float(np.abs(ds.vy.values).max()), float(ds.power_to_water.values[late].mean()))
    (v1, p1), (v2, p2) = runs[0.5], runs[1.0]
    assert v1 == pytest.approx(v2, rel=0.1)
    assert p1 == pytest.approx(p2, rel=0.1)


def test_a_bad_end_time_is_refused_before_the_flow_is_built():
    cfg = load_config("control", {**COARSE, "drive.kind": "prescribed"})
    with pytest.raises(ValueError, match=r"t_end = -1\.0: must be a finite time > 0 s"):
        simulate_navier_stokes(cfg, t_end=-1.0)


def test_a_restart_in_navier_stokes_water_is_refused_naming_what_was_given():
    from anguilliform import simulate

    cfg = load_config("control", {**COARSE, "drive.kind": "prescribed"})
    with pytest.raises(
        ValueError, match=r"navier_stokes' with reference = False, .*t_start = 0\.5 s"
    ):
        simulate(cfg, t_start=0.5)


def test_link_torques_carry_the_flows_moment_in_si():
    """Moment transfer: the flow's torque on the whole body about the box's origin, summed over
    its cells (the SI cell forces at the cells' centres in m), equals the sum over links of
    T_i + r_i x F_i from the per-link loads (N m, N, midpoints in m)."""
    run = CoupledRun(load_config("control", {**COARSE, "drive.kind": "prescribed"}))
    for _ in range(15):
        run.step()
    o = run.flow_step()
    g = run.grid
    f = run.lat.F * g.force  # (nx + 2, ny + 2, 2) N per cell
    x = (run.x0 + (np.arange(g.nx + 2) - 0.5) * g.dx)[:, None] * np.ones(g.ny + 2)
    y = ((np.arange(g.ny + 2) - 0.5) * g.dx)[None, :] * np.ones((g.nx + 2, 1))
    body = o.owner >= 0
    cells = float(np.sum((x * f[..., 1] - y * f[..., 0])[body]))
    xm, ym, _, _ = run.midpoints(run.y)
    fx, fy, tq = run.loads
    links = float(np.sum(tq + xm * fy - (ym + run.y_shift) * fx))
    assert abs(cells) > 0
    assert links == pytest.approx(cells, rel=1e-9, abs=1e-12 * float(np.abs(fy).sum()))


def _impulse_defect(passes: int) -> np.ndarray:
    """(2,) |change of the chain's momentum sum m_i v_i - the flow's impulse sum F_i dt| over flow
    steps 40-80 of the prescribed swimmer at 32 cells, in x and y, over the impulse's absolute
    sum."""
    cfg = {**COARSE, "drive.kind": "prescribed", "fluid.coupling_iterations": passes}
    run = CoupledRun(load_config("control", cfg))
    for _ in range(40):
        run.step()
    m, dt = run.sw.mass, run.grid.dt
    p0 = np.sum(m * run.velocities()[:2], axis=1)
    impulse, scale = np.zeros(2), np.zeros(2)
    for _ in range(40):
        run.step()
        impulse += run.loads[:2].sum(axis=1) * dt
        scale += np.abs(run.loads[:2].sum(axis=1)) * dt
    dp = np.sum(m * run.velocities()[:2], axis=1) - p0
    return np.abs(dp - impulse) / scale


def test_the_chains_momentum_changes_by_the_flows_impulse():
    """Momentum: the chain's momentum changes by the flow's impulse alone once the sub-iterations
    converge: the stabilisation's lagged inertia (added to the frozen loads) and its implicit
    counterpart (in the chain's mass matrix) cancel only at the fixed point, so the defect is the
    last pass's residual times that inertia, and it falls as the passes are added. Measured
    (x, y): 0.33, 0.0038 with 6 passes, 0.0020, 0.00034 with 24: held at 1 % with 24 passes, and
    a tenfold fall from 6 (x, the swimming direction, where the net force is a small residue of
    large lateral ones)."""
    coarse, fine = _impulse_defect(6), _impulse_defect(24)
    assert np.all(fine < 0.01)
    assert fine[0] < 0.1 * coarse[0]
