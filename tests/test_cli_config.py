"""``anguilliform config show`` and the parameter reference's source (config/symbols.py): every key
the symbol map names exists, every key has its row, and the printed TOML reads back equal."""

import tomllib

import pytest
from typer.testing import CliRunner

from anguilliform.cli import app
from anguilliform.config import list_presets, load_config
from anguilliform.config.sections import SECTIONS
from anguilliform.config.symbols import SYMBOLS, parameter_rows, unit_of

ALL_KEYS = {f"{s}.{k}" for s, model in SECTIONS.items() for k in model.model_fields}


def _show(*args):
    res = CliRunner().invoke(app, ["config", "show", *map(str, args)])
    return res


def test_every_symbol_names_a_key():
    assert set(SYMBOLS) <= ALL_KEYS, sorted(set(SYMBOLS) - ALL_KEYS)


def test_the_paper_symbols_of_the_spec_are_mapped():
    want = {"E": "body.young_modulus", "γ̄": "body.damping", "ζ": "muscle.force_density"}
    want |= {"c_ζ": "muscle.curvature_gain", "λ": "muscle.constant_lambda", "K": "drive.amplitude"}
    want |= {"α": "muscle.constant_alpha"}
    for symbol, key in want.items():
        assert SYMBOLS[key] == symbol
    assert "k₁" in SYMBOLS["muscle.parameter_set"]


def test_every_key_has_one_row():
    assert [r.key for r in parameter_rows()] == [
        f"{s}.{k}" for s, model in SECTIONS.items() for k in model.model_fields
    ]


@pytest.mark.parametrize(
    ("description", "unit"),
    [
        ("body length l (m)", "m"),
        ("b(s) = b0 (1 - taper s/l) (dimensionless)", "dimensionless"),
        ("viscous coefficient gamma-bar (N s/m^2)", "N s/m^2"),
        ("absolute tolerance (m, rad, m/s; stress scaled by P0)", "m, rad, m/s"),
        ("zeta of (S 37) (dimensionless, spec §7)", "dimensionless"),
        ("number of rigid links N", ""),
        ("J = rho h (I + A h^2/12) or rho h (I + a b h^2/12) (spec §2, §10)", ""),
    ],
)
def test_unit_of_a_description(description, unit):
    assert unit_of(description) == unit


@pytest.mark.parametrize("preset", sorted(list_presets()))
def test_show_reads_back_equal(tmp_path, preset):
    res = _show(preset)
    assert res.exit_code == 0, res.output
    path = tmp_path / "shown.toml"
    path.write_text(res.stdout)
    assert load_config(path) == load_config(preset)


def test_show_with_set_and_reading_reads_back_equal(tmp_path):
    from anguilliform.experiments.readings import apply_reading, list_readings, load_reading

    reading = sorted(list_readings())[0]
    res = _show(
        "control", "--set", "body.damping=30", "-s", "simulation.n_links=42", "--reading", reading
    )
    assert res.exit_code == 0, res.output
    path = tmp_path / "mine.toml"
    path.write_text(res.stdout)
    over = {**apply_reading("control", load_reading(reading)), "body.damping": 30.0}
    want = load_config("control", {**over, "simulation.n_links": 42})
    assert load_config(path) == want
    assert load_config(path).body.damping == 30.0


def test_show_comments_carry_units_and_symbols():
    text = _show("control").stdout
    tomllib.loads(text)  # valid TOML
    lines = text.splitlines()
    assert any(line.startswith("young_modulus = ") and line.endswith("# Pa (E)") for line in lines)
    assert any(line.startswith("curvature_gain = ") and "(c_ζ)" in line for line in lines)
    assert any(line.startswith("t_end = ") and line.endswith("# s") for line in lines)


def test_show_refuses_an_invalid_override():
    res = _show("control", "--set", "body.taper=2")
    assert res.exit_code == 2
    assert "body.taper" in res.stderr


def test_run_accepts_the_shown_file(tmp_path, monkeypatch):
    """``anguilliform run`` resolves the file as it resolves the preset (the simulation mocked)."""
    import importlib

    run_mod = importlib.import_module("anguilliform.cli.run")  # the module, not the command
    seen = {}

    def fake_integrate(config, *args):
        seen["config"] = config
        raise SystemExit(0)

    monkeypatch.setattr(run_mod, "_integrate", fake_integrate)
    path = tmp_path / "c.toml"
    path.write_text(_show("no_taper").stdout)
    CliRunner().invoke(app, ["run", str(path), "-o", str(tmp_path / "o.nc")])
    assert seen["config"] == load_config("no_taper")
