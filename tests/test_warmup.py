"""``anguilliform warmup`` (driver/warmup.py): each method's short run, a failure reported and
not raised, an unknown method refused before any work."""

from typer.testing import CliRunner

from anguilliform.cli import app
from anguilliform.driver import warmup


def test_warm_kernels_runs_each_method_and_reports_it() -> None:
    seen = []
    out = warmup.warm_kernels(["dopri5"], lambda m, cpu, e: seen.append((m, e)))
    assert list(out) == ["dopri5"] and out["dopri5"] is not None and out["dopri5"] >= 0.0
    assert seen == [("dopri5", None)]


def test_a_failing_method_is_reported_and_the_others_still_run(monkeypatch) -> None:
    calls = []

    def fake(config, **kw):
        calls.append(config.simulation.method)
        if config.simulation.method == "ark4":
            raise RuntimeError("no compiler")

    monkeypatch.setattr(warmup, "simulate", fake)
    errors = {}
    out = warmup.warm_kernels(["ark4", "dopri5"], lambda m, cpu, e: errors.setdefault(m, e))
    assert calls == ["ark4", "dopri5"]
    assert out["ark4"] is None and out["dopri5"] is not None
    assert isinstance(errors["ark4"], RuntimeError) and errors["dopri5"] is None
    result = CliRunner().invoke(app, ["warmup", "-m", "ark4", "-m", "dopri5"])
    assert result.exit_code == 1
    assert "ark4: not compiled ahead (no compiler)" in result.output
    assert "dopri5: ready" in result.output


def test_an_unknown_method_is_refused_naming_the_allowed_ones() -> None:
    result = CliRunner().invoke(app, ["warmup", "--method", "RK45"])
    assert result.exit_code == 2
    assert "--method 'RK45'" in result.output and "dopri5, ark4, rkc, rosw" in result.output
