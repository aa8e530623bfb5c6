"""The explorer without a browser: its worker and cache (:class:`anguilliform.explore.runner.Runner`),
its controls' configuration (the command line's validation) and the command's options."""

from __future__ import annotations

import time

import pytest
from typer.testing import CliRunner

from anguilliform import ConfigError, load_config, open_result
from anguilliform._version import config_hash
from anguilliform.cli import app
from anguilliform.explore import controls
from anguilliform.explore.runner import Runner


def _wait(job, states, timeout=240.0):
    deadline = time.monotonic() + timeout
    while job.state not in states:
        assert time.monotonic() < deadline, f"job still {job.state} after {timeout:g} s"
        time.sleep(0.05)


def test_a_newer_request_cancels_the_running_run_and_the_cache_answers(tmp_path):
    runner = Runner(tmp_path)
    try:
        long = load_config("control", {"simulation.stop": "t_end", "simulation.t_end": 100.0})
        first = runner.request("page", long)
        _wait(first, ("running",))
        pid = runner._proc.pid
        time.sleep(0.5)  # inside simulate, its own SIGINT handling in place
        short = load_config("control", {"simulation.n_links": 8, "simulation.t_end": 4.0,
                                        "simulation.stop": "t_end"})  # fmt: skip
        second = runner.request("page", short)
        _wait(first, ("cancelled", "done", "failed"))
        assert first.state == "cancelled"  # 100 s of swimming take far longer
        assert not first.nc.exists()
        _wait(second, ("done", "failed", "refused"))
        assert second.state == "done", second.message
        assert runner._proc.pid == pid  # the same worker, its kernels still loaded
        stored = open_result(second.nc)
        assert config_hash(stored.config.to_toml()) == second.key
        again = runner.request("another page", short)
        assert again.state == "done" and again.nc == second.nc  # from the cache, at once
    finally:
        runner.close()
    assert runner._proc is None


def test_a_bad_configuration_is_refused_with_the_command_lines_message():
    values = controls.widget_values("control", controls.NO_READING)
    with pytest.raises(ConfigError) as exc:
        controls.make_config("control", controls.NO_READING, {**values, "body.taper": 1.0})
    with pytest.raises(ConfigError) as cli:
        load_config("control", {"body.taper": 1.0})
    assert str(exc.value) == str(cli.value)
    assert "body.taper" in str(exc.value) and "\n" not in str(exc.value).strip()
    with pytest.raises(ConfigError, match=r"body\.length = 1\.0: not a control .*body\.damping"):
        controls.make_config("control", controls.NO_READING, {"body.length": 1.0})


def test_controls_make_the_configuration_of_the_same_set_overrides():
    values = controls.widget_values("no_damping", controls.NO_READING)
    assert values["body.damping"] == 0.0
    config, sets = controls.make_config(
        "no_damping", controls.NO_READING, {**values, "body.young_modulus": 2000.0}
    )
    assert sets == {"body.young_modulus": 2000.0}
    assert config.to_toml() == load_config("no_damping", sets).to_toml()
    assert controls.published("control")["wave_speed_ratio"] == "0.78"
    assert controls.published("no_taper")["wave_speed_ratio"] == "≈ 1"
    assert set(controls.experiments()) >= {"control", "no_damping", "no_lv", "turn"}
    assert "cpg" not in controls.experiments()
    from anguilliform.experiments.readings import apply_reading, load_reading

    over = apply_reading("control", load_reading("best_fit"))
    config, sets = controls.make_config(
        "control", "best_fit", controls.widget_values("control", "best_fit")
    )
    assert sets == {} and config.to_toml() == load_config("control", over).to_toml()


@pytest.fixture
def served(monkeypatch):
    pytest.importorskip("panel", reason="the explore extra is not installed")
    import anguilliform.explore

    calls = []
    monkeypatch.setattr(anguilliform.explore, "serve", lambda *a: calls.append(a))
    return calls


def test_binds_to_loopback_by_default_and_warns_when_opened(served):
    r = CliRunner().invoke(app, ["explore", "--no-browser"])
    assert r.exit_code == 0, r.output
    assert served[-1] == (5006, "127.0.0.1", None, False)
    assert "warning" not in r.output
    r = CliRunner().invoke(app, ["explore", "--host", "0.0.0.0", "--port", "8123"])
    assert r.exit_code == 0, r.output
    assert served[-1] == (8123, "0.0.0.0", None, True)
    assert "warning:" in r.output and "0.0.0.0" in r.output


def test_bad_options_are_refused_before_serving(served):
    r = CliRunner().invoke(app, ["explore", "--reading", "nope"])
    assert r.exit_code == 2 and "--reading 'nope'" in r.output
    r = CliRunner().invoke(app, ["explore", "--port", "70000"])
    assert r.exit_code == 2 and "70000" in r.output
    assert not served
