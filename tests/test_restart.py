"""Restart: a run continued from its result file equals the uninterrupted run."""

import numpy as np
import pytest

from anguilliform import load_config, open_result, simulate
from anguilliform.model.state import FINAL_STATE

CASES = {
    "control": {},
    "prescribed": {},
    # the filtered strain is part of the state: a continued run must restore it
    "cpg_feedback": {"cpg.feedback_delay": 0.05},
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_restart_equals_uninterrupted_run(name, tmp_path):
    over = {"simulation.stop": "t_end", **CASES[name]}
    full = simulate(load_config(name, {**over, "simulation.t_end": 8.0})).dataset
    first = simulate(load_config(name, {**over, "simulation.t_end": 4.0}), output=tmp_path / "a.nc")
    second = simulate(
        load_config(name, {**over, "simulation.t_end": 8.0}), initial=open_result(tmp_path / "a.nc")
    ).dataset
    assert float(first.dataset.time[-1]) == 4.0 and float(second.time[0]) == 4.0
    tail = full.sel(time=slice(4.0 - 1e-9, None))
    assert tail.time.size == second.time.size
    np.testing.assert_allclose(second.time, tail.time, rtol=0, atol=1e-12)
    scale = np.abs(full[FINAL_STATE].values) + 1e-3  # relative, with a floor for entries near 0
    err = np.abs(second[FINAL_STATE].values - full[FINAL_STATE].values) / scale
    assert err.max() < 1e-8, full.state.values[int(np.argmax(err))]
    for var in ("x", "y", "phi", "omega"):
        np.testing.assert_allclose(second[var].values, tail[var].values, rtol=1e-8, atol=1e-10)


def test_restart_refuses_a_different_state_layout(tmp_path):
    simulate(load_config("prescribed", {"simulation.t_end": 1.0}), output=tmp_path / "p.nc")
    cfg = load_config("prescribed", {"simulation.t_end": 2.0, "simulation.n_links": 30})
    with pytest.raises(ValueError, match="n_links = 30"):
        simulate(cfg, initial=open_result(tmp_path / "p.nc"))


def test_final_state_holds_every_component():
    ds = simulate(
        load_config(
            "cpg_feedback",
            {"simulation.stop": "t_end", "simulation.t_end": 1.0, "cpg.feedback_delay": 0.05},
        )
    ).dataset
    labels = list(ds.state.values)
    assert any(lab.startswith("cpg_strain") for lab in labels)
    assert "cpg_strain" in ds and np.abs(ds.cpg_strain.values).max() > 0
    assert ds[FINAL_STATE].size == len(labels)


def test_cli_restart_equals_uninterrupted_run(tmp_path):
    import json

    from typer.testing import CliRunner

    from anguilliform.cli import app

    runner = CliRunner()
    common = ["--no-plot", "--json", "--set", "simulation.stop=t_end"]
    a = runner.invoke(
        app, ["run", "prescribed", "--t-end", "2", "-o", str(tmp_path / "a.nc"), *common]
    )
    assert a.exit_code == 0, a.output
    b = runner.invoke(
        app,
        [
            "run",
            "prescribed",
            "--restart",
            str(tmp_path / "a.nc"),
            "--t-end",
            "4",
            "-o",
            str(tmp_path / "b.nc"),
            *common,
        ],
    )
    full = runner.invoke(
        app, ["run", "prescribed", "--t-end", "4", "-o", str(tmp_path / "c.nc"), *common]
    )
    assert b.exit_code == 0 and full.exit_code == 0, b.output + full.output
    mb, mf = json.loads(b.stdout), json.loads(full.stdout)
    for k in ("swim_speed", "tail_amplitude", "curvature_wave_speed", "heading"):
        assert mb[k] == pytest.approx(mf[k], rel=1e-8), k
    same = runner.invoke(
        app,
        ["run", "prescribed", "--restart", str(tmp_path / "a.nc"), "-o", str(tmp_path / "a.nc")],
    )
    assert same.exit_code == 2 and "overwrite the restart file" in same.output


def test_cli_restart_shorter_than_a_cycle_writes_its_result(tmp_path):
    """Continuing for half a cycle has no cycle metrics: the result is written, the samples
    continue the first file's, and the CLI warns in one line instead of failing."""
    from typer.testing import CliRunner

    from anguilliform.cli import app

    runner = CliRunner()
    a = runner.invoke(app, ["run", "control", "--t-end", "1", "-o", str(tmp_path / "a.nc")])
    assert a.exit_code == 0, a.output
    b = runner.invoke(
        app,
        ["run", "control", "--restart", str(tmp_path / "a.nc"), "--t-end", "1.5",
         "-o", str(tmp_path / "b.nc"), "--plot"],
    )  # fmt: skip
    assert b.exit_code == 0, b.output
    assert "no metrics and no snapshot PNG" in b.output and "Traceback" not in b.output
    assert not (tmp_path / "b.png").exists()
    t = open_result(tmp_path / "b.nc").dataset["time"].values
    assert t[0] == pytest.approx(1.0) and t[-1] == pytest.approx(1.5)


def test_cli_restart_warns_in_one_line_of_each_key_that_differs_from_the_files(tmp_path):
    """A continuation with another configuration than the file's runs (a change mid-run is an
    experiment), but says which keys differ and their two values; the end time is not one of
    them, and the same configuration gets no warning."""
    from typer.testing import CliRunner

    from anguilliform.cli import app

    runner = CliRunner()
    a = tmp_path / "a.nc"
    first = ["run", "prescribed", "--t-end", "1", "--set", "body.damping=40"]
    assert runner.invoke(app, [*first, "-o", str(a)]).exit_code == 0
    same = runner.invoke(
        app,
        ["run", "prescribed", "--set", "body.damping=40", "--restart", str(a), "--t-end", "1.5",
         "-o", str(tmp_path / "b.nc")],
    )  # fmt: skip
    assert same.exit_code == 0, same.output
    assert "differs" not in same.output
    other = runner.invoke(
        app,
        ["run", "prescribed", "--restart", str(a), "--t-end", "1.5", "-o", str(tmp_path / "c.nc")],
    )
    assert other.exit_code == 0, other.output
    lines = [x for x in other.output.splitlines() if "differs from the restart file" in x]
    default = load_config("prescribed").body.damping
    assert len(lines) == 1 and f"body.damping (file 40.0, now {default!r})" in lines[0]
    assert "simulation.t_end" not in lines[0]
