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
