"""Sweeps: designs, local and Dask execution, faults, resume, Sobol' wiring."""

import json
import logging
import math
import os
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from anguilliform import ConfigError, load_config
from anguilliform.experiments.sweep import (
    Journal,
    SweepDirectoryError,
    SweepSpec,
    load_sweep,
    point_key,
    run_point,
    run_sweep,
    sobol_indices,
)

GRID = """
base = "prescribed"
design = "grid"
[fixed]
"simulation.t_end" = 1.0
"simulation.n_links" = 8
[parameters]
"drive.amplitude" = { values = [8.0, 16.0] }
"body.damping" = { values = [25.0, 50.0] }
"""


def _spec(tmp_path: Path, text: str = GRID, name: str = "g.toml") -> SweepSpec:
    p = tmp_path / name
    p.write_text(text)
    return load_sweep(p)


def _table(out: Path) -> xr.Dataset:
    return xr.load_dataset(out / "results.nc", engine="h5netcdf")


def killer(base, overrides, keep=None):
    """Kills its worker process for one point (a segfault stand-in)."""
    if overrides["drive.amplitude"] == 8.0 and overrides["body.damping"] == 50.0:
        os._exit(3)
    return run_point(base, overrides, keep)


def test_ishigami_indices_match_known_values():
    spec = SweepSpec(
        "ishigami",
        "control",
        "sobol",
        {f"x{i}": {"low": -math.pi, "high": math.pi} for i in (1, 2, 3)},
        samples=2048,
        seed=7,
    )
    x = np.array([[p[f"x{i}"] for i in (1, 2, 3)] for p in spec.points()])
    y = np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])
    idx = sobol_indices(spec.problem(), y, seed=7)
    np.testing.assert_allclose(idx["S1"], [0.3139, 0.4424, 0.0], atol=0.04)
    np.testing.assert_allclose(idx["ST"], [0.5576, 0.4424, 0.2437], atol=0.04)


def test_designs_are_deterministic_and_in_range(tmp_path):
    text = (
        GRID.replace('design = "grid"', 'design = "lhs"\nsamples = 10\nseed = 3')
        .replace("{ values = [8.0, 16.0] }", '{ low = 5.0, high = 20.0, scale = "log" }')
        .replace("{ values = [25.0, 50.0] }", "{ low = 10.0, high = 60.0 }")
    )
    a, b = _spec(tmp_path, text).points(), _spec(tmp_path, text).points()
    assert a == b and len(a) == 10
    amp = np.array([p["drive.amplitude"] for p in a])
    assert amp.min() >= 5 and amp.max() <= 20
    # Latin hypercube: one sample in each of the 10 equal-probability strata of log amplitude
    strata = np.floor(10 * np.log(amp / 5) / np.log(4)).astype(int)
    assert sorted(strata) == list(range(10))


def test_invalid_sweep_rejected_before_work(tmp_path):
    with pytest.raises(ConfigError, match=r"body\.dampng"):
        _spec(tmp_path, GRID.replace('"body.damping"', '"body.dampng"'))
    with pytest.raises(ConfigError, match="design = 'cube'"):
        _spec(tmp_path, GRID.replace('design = "grid"', 'design = "cube"'))


@pytest.mark.slow  # 18 s: a dask cluster is started
def test_local_and_dask_give_the_same_table(tmp_path):
    from distributed import Client, LocalCluster

    spec = _spec(tmp_path)
    c1 = run_sweep(spec, tmp_path / "local", jobs=2, progress=False)
    assert c1 == {"total": 4, "done": 4, "ok": 4, "failed": 0, "computed": 4, "unsteady": 4}
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cl,
        Client(cl) as client,
    ):
        c2 = run_sweep(spec, tmp_path / "dask", scheduler=client, progress=False)
    assert c2 == c1
    a, b = _table(tmp_path / "local"), _table(tmp_path / "dask")
    for v in a.data_vars:
        if "wall_time" not in v:
            np.testing.assert_array_equal(a[v].values, b[v].values)
    assert float(a["metric.swim_speed"].min()) > 0


@pytest.mark.slow  # 17 s: two process pools
def test_failures_are_recorded_and_the_sweep_goes_on(tmp_path):
    spec = _spec(tmp_path)
    out = tmp_path / "kill"
    c = run_sweep(spec, out, jobs=2, progress=False, runner=killer)
    assert c["done"] == 4 and c["ok"] == 3 and c["failed"] == 1
    t = _table(out)
    bad = t.status.values != "ok"
    assert "worker process died" in str(t.error.values[bad][0])
    assert np.isfinite(t["metric.swim_speed"].values[~bad]).all()


def test_run_that_raises_is_recorded(tmp_path):
    res = run_point("prescribed", {"simulation.t_end": 1.0, "simulation.n_links": 1})
    assert res["status"] == "failed" and "simulation.n_links" in res["error"]


@pytest.mark.slow  # 10 s: two sweeps; the interrupted sweep resumes by default
def test_resume_computes_only_missing_points(tmp_path):
    out = tmp_path / "res"
    spec = _spec(tmp_path)
    assert run_sweep(spec, out, jobs=2, progress=False)["computed"] == 4
    journal = out / "journal.jsonl"
    lines = journal.read_text().splitlines()
    # an interrupted sweep: two runs finished, the second line torn by a crash mid-write
    journal.write_text(lines[0] + "\n" + lines[1][: len(lines[1]) // 2])
    c = run_sweep(spec, out, jobs=2, progress=False)
    assert c["computed"] == 3 and c["done"] == 4 and c["ok"] == 4
    assert len(_table(out).run) == 4


@pytest.mark.slow  # 10 s: three sweeps
def test_edited_spec_is_refused_and_overwrite_starts_over(tmp_path):
    out = tmp_path / "ed"
    run_sweep(_spec(tmp_path), out, jobs=2, progress=False)
    longer = _spec(tmp_path, GRID.replace('t_end" = 1.0', 't_end" = 2.0'), "g2.toml")
    with pytest.raises(SweepDirectoryError, match=r'fixed\."simulation\.t_end": 1\.0 -> 2\.0'):
        run_sweep(longer, out, jobs=2, progress=False)
    other_base = _spec(tmp_path, GRID.replace('"prescribed"', '"control"'), "g3.toml")
    with pytest.raises(SweepDirectoryError, match="base: 'prescribed' -> 'control'"):
        run_sweep(other_base, out, jobs=2, progress=False)
    assert _table(out)["metric.simulated_time_s"].values.tolist() == [1.0] * 4  # untouched
    c = run_sweep(longer, out, jobs=2, progress=False, overwrite=True)
    assert c["computed"] == 4 and c["ok"] == 4
    assert _table(out)["metric.simulated_time_s"].values.tolist() == [2.0] * 4
    assert len((out / "journal.jsonl").read_text().splitlines()) == 4
    # the same specification under another file name (or reformatted) resumes
    (tmp_path / "copy.toml").write_text((tmp_path / "g2.toml").read_text() + "\n# a comment\n")
    assert run_sweep(load_sweep(tmp_path / "copy.toml"), out, progress=False)["computed"] == 0


def test_point_identity_is_the_resolved_configuration_and_version():
    spec = SweepSpec(
        "s",
        "prescribed",
        "points",
        {},
        {"simulation.t_end": 1.0},
        [{"body.damping": 25.0}, {"body.damping": 50.0}],
    )
    _, keys = spec.resolve()
    cfg = load_config("prescribed", {"simulation.t_end": 1.0, "body.damping": 25.0})
    assert keys[0] == point_key(cfg.to_toml()) != point_key(cfg.to_toml(), version="0.0.0")
    # the default value written out is the same configuration as leaving it out
    same = SweepSpec(
        "s",
        "prescribed",
        "points",
        {},
        {"simulation.t_end": 1.0},
        [{"body.damping": 25.0, "body.taper": cfg.body.taper}],
    )
    assert same.resolve()[1][0] == keys[0]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ('"simulation.n_links" = 8', '"simulation.n_links" = 8\n"body.damping" = 5.0'),
            "'body.damping': given both in \\[fixed\\] and in \\[parameters\\]",
        ),
        (
            ("[25.0, 50.0]", "[25.0, 50.0, 25]"),
            r'parameters\."body\.damping"\.values = \[25\.0, 50\.0, 25\]: 25 given twice',
        ),
        (
            (
                'design = "grid"',
                'design = "points"\n[[points]]\n"body.damping" = 1.0\n'
                '[[points]]\n"body.damping" = 1',
            ),
            "not used by design = 'points'",
        ),
        (
            ("{ values = [8.0, 16.0] }", "{ valeus = [8.0] }"),
            r'parameters\."drive\.amplitude"\.valeus: unknown key \(allowed: values, low, high, scale\)',
        ),
        (('design = "grid"', 'design = "grid"\nseed = -1'), "seed = -1: input should be greater"),
        (('design = "grid"', 'design = "grid"\nsamples = 2.5'), "samples = 2.5: input should be"),
        (("{ values = [8.0, 16.0] }", "{ low = 1.0, high = nan }"), "design = 'grid' needs"),
        (
            ('"simulation.t_end" = 1.0', '"simulation.t_end" = 1.0\n"simulation.t_end" = 2.0'),
            r"invalid TOML: .*line 6",
        ),
    ],
)
def test_invalid_specs_name_file_key_and_value(tmp_path, edit, message):
    with pytest.raises(ConfigError, match=r"g\.toml: .*" + message):
        _spec(tmp_path, GRID.replace(*edit))


def test_ranged_and_sobol_rules(tmp_path):
    lhs = (
        GRID.replace('design = "grid"', 'design = "sobol"\nsamples = 8')
        .replace("{ values = [8.0, 16.0] }", "{ low = 5.0, high = inf }")
        .replace("{ values = [25.0, 50.0] }", "{ low = 10.0, high = 60.0 }")
    )
    with pytest.raises(ConfigError, match=r'"drive\.amplitude"\.high = inf: must be a finite'):
        _spec(tmp_path, lhs)
    with pytest.raises(ConfigError, match="samples = 6: must be a power of 2"):
        _spec(tmp_path, lhs.replace("samples = 8", "samples = 6").replace("inf", "20.0"))
    dup = GRID.replace('design = "grid"', 'design = "points"').split("[parameters]")[0]
    dup += '[[points]]\n"body.damping" = 25.0\n[[points]]\n"body.damping" = 25\n'
    with pytest.raises(ConfigError, match=r"points 0 .* and 1 .* are the same configuration"):
        _spec(tmp_path, dup)
    # unquoted dotted keys are the same keys
    dotted = GRID.replace('"simulation.t_end"', "simulation.t_end").replace(
        '"body.damping"', "body.damping"
    )
    assert _spec(tmp_path, dotted).points() == _spec(tmp_path).points()


def test_journal_skips_torn_and_keyless_lines_and_appends_on_a_new_line(tmp_path, caplog):
    row = {
        "key": "a",
        "index": 0,
        "point": {"x": 1.0},
        "status": "ok",
        "error": "",
        "metrics": {"m": 2.0},
        "wall_time_s": 0.1,
    }
    good = json.dumps(row)
    (tmp_path / "journal.jsonl").write_text(
        good + "\n" + json.dumps({"index": 1}) + "\n[1, 2]\n" + good.replace('"a"', '"b"')[:30]
    )
    with caplog.at_level(logging.WARNING, logger="anguilliform.experiments.sweep"):
        j = Journal(tmp_path)
    assert list(j.rows) == ["a"]
    msgs = [r.getMessage() for r in caplog.records]
    assert any("line 2: no valid key" in m for m in msgs), msgs
    assert any("line 3: no valid key" in m for m in msgs), msgs
    assert any("line 4: not valid JSON" in m for m in msgs), msgs
    j.add({**row, "key": "c"})
    lines = (tmp_path / "journal.jsonl").read_text().splitlines()
    assert json.loads(lines[-1])["key"] == "c" and len(lines) == 5
    assert list(Journal(tmp_path).rows) == ["a", "c"]


def test_an_interrupt_inside_a_journal_write_waits_until_the_row_is_kept(tmp_path, monkeypatch):
    # SIGINT arrives while the row is being serialised: it is delivered only once the row is on
    # disk and in memory, so the table written at the interrupt and the journal agree
    from anguilliform.experiments.sweep import journal as jmod

    dumps = json.dumps

    def dumps_then_interrupted(*a, **k):
        os.kill(os.getpid(), signal.SIGINT)
        return dumps(*a, **k)

    j = Journal(tmp_path)
    monkeypatch.setattr(jmod.json, "dumps", dumps_then_interrupted)
    with pytest.raises(KeyboardInterrupt):
        j.add(
            {
                "key": "a",
                "index": 0,
                "point": {"x": 1.0},
                "status": "ok",
                "error": "",
                "metrics": {"m": 2.0},
                "wall_time_s": 0.1,
            }
        )
    monkeypatch.undo()
    assert list(j.rows) == ["a"]
    assert list(Journal(tmp_path).rows) == ["a"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def _interrupter(base, overrides, keep=None):
    """Sends SIGINT to the sweep (its parent) on one point, as a Ctrl-C would, then hangs."""
    if overrides["drive.amplitude"] == 16.0 and overrides["body.damping"] == 50.0:
        os.kill(os.getppid(), signal.SIGINT)
        time.sleep(600)
    return run_point(base, overrides, keep)


def test_interrupt_stops_workers_keeps_finished_runs_and_resumes(tmp_path):
    from anguilliform.experiments._workers import Interrupted, interrupts

    out = tmp_path / "int"
    spec = _spec(tmp_path)
    t0 = time.monotonic()
    with interrupts(), pytest.raises(Interrupted) as info:
        run_sweep(spec, out, jobs=1, progress=False, runner=_interrupter)
    assert time.monotonic() - t0 < 120  # the hanging worker was not waited for
    exc = info.value
    assert (exc.signum, exc.exit_code, exc.total) == (signal.SIGINT, 130, 4)
    assert exc.done == 3 == len(_table(out).run)  # jobs=1: the first three finished
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    c = run_sweep(spec, out, jobs=1, progress=False)
    assert c["computed"] == 1 and c["ok"] == 4


def test_an_interrupt_during_a_harvest_keeps_every_finished_run(tmp_path, monkeypatch):
    # Under load one wait can return several finished runs. An interrupt while the first of them is
    # journaled must not drop the others (several finished runs arrive in one wait under load). Here the
    # first wait returns two finished runs and SIGINT arrives inside the first journal write.
    import types

    from anguilliform.experiments._workers import Interrupted, interrupts
    from anguilliform.experiments.sweep import journal as jmod
    from anguilliform.experiments.sweep import run as rmod

    real_wait = rmod.wait
    waited, interrupted = [], []

    def wait_until_two(fs, timeout=None, return_when="ALL_COMPLETED"):
        if waited:
            return real_wait(fs, timeout=timeout, return_when=return_when)
        waited.append(True)
        fs = set(fs)
        while sum(f.done() for f in fs) < 2:
            time.sleep(0.01)
        done = {f for f in fs if f.done()}
        return done, fs - done

    def dumps_interrupted_once(*a, **k):
        if waited and not interrupted:
            interrupted.append(True)
            os.kill(os.getpid(), signal.SIGINT)  # held by the journal until the row is kept
        return json.dumps(*a, **k)

    monkeypatch.setattr(rmod, "wait", wait_until_two)
    shim = types.SimpleNamespace(
        dumps=dumps_interrupted_once, loads=json.loads, JSONDecodeError=json.JSONDecodeError
    )
    monkeypatch.setattr(jmod, "json", shim)
    out = tmp_path / "int"
    spec = _spec(tmp_path)
    with interrupts(), pytest.raises(Interrupted) as info:
        run_sweep(spec, out, jobs=1, progress=False)
    monkeypatch.undo()
    kept = Journal(out).rows
    keys = spec.resolve()[1]
    assert keys[0] in kept and keys[1] in kept  # both runs the first wait returned
    assert info.value.done == len(kept) == len(_table(out).run) >= 2
    lines = (out / "journal.jsonl").read_text().splitlines()
    assert len(lines) == len(kept)  # no run journaled twice
    c = run_sweep(spec, out, jobs=1, progress=False)
    assert c["ok"] == 4 and c["computed"] == 4 - len(kept)


def _cli(*args):
    from typer.testing import CliRunner

    from anguilliform.cli import app

    return CliRunner().invoke(app, [str(a) for a in args])


def test_cli_refusals_are_one_line_exit_2_and_write_nothing(tmp_path):
    good = tmp_path / "g.toml"
    good.write_text(GRID)
    out = tmp_path / "s"
    out.mkdir()
    (out / "spec.json").write_text(json.dumps({"base": "prescribed", "design": "grid"}))
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    # a finished-looking sweep directory whose report must survive a bad --metrics
    rep = tmp_path / "rep"
    rep.mkdir()
    j = Journal(rep)
    j.add(
        {
            "key": "k",
            "index": 0,
            "point": {"body.damping": 1.0},
            "status": "ok",
            "error": "",
            "metrics": {"swim_speed": 0.3},
            "wall_time_s": 0.1,
        }
    )
    j.write_table(["k"])
    (rep / "spec.json").write_text(
        json.dumps(
            {
                "name": "r",
                "base": "control",
                "design": "points",
                "parameters": {},
                "points_list": [{"body.damping": 1.0}],
            }
        )
    )
    (rep / "report.md").write_text("good report")
    overlap = tmp_path / "o.toml"
    overlap.write_text(
        GRID.replace('"simulation.n_links" = 8', '"simulation.n_links" = 8\n"body.damping" = 5.0')
    )
    cases = [
        (["sweep", good, "-o", out], "holds a sweep written without point identities"),
        (
            ["sweep", overlap, "-o", tmp_path / "n"],
            r"o\.toml: 'body\.damping': given both in \[fixed\] and in \[parameters\]",
        ),
        (["sweep", good, "-o", a_file], "exists and is not a directory"),
        (
            ["sweep", good, "-o", tmp_path / "n", "--scheduler", "tcp://127.0.0.1:1"],
            "scheduler 'tcp://127.0.0.1:1': cannot connect",
        ),
        (
            ["sweep-report", rep, "--metrics", "swim_speed,nonsense"],
            "'nonsense' not in .* \\(available: swim_speed\\)",
        ),
        (
            ["reproduce", "--quick", "--only", "control", "-o", a_file],
            "--output '.*file.txt': exists and is not a directory",
        ),
    ]
    for args, message in cases:
        t0 = time.monotonic()
        r = _cli(*args)
        assert r.exit_code == 2, (args, r.output)
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert re.search(message, " ".join(r.stderr.split())), (message, r.stderr)
        assert time.monotonic() - t0 < 30, args
    assert not (tmp_path / "n").exists() and a_file.read_text() == "x"
    assert (rep / "report.md").read_text() == "good report"
    assert sorted(p.name for p in out.iterdir()) == ["spec.json"]


def test_every_example_in_the_docs_loads(tmp_path):
    text = (Path(__file__).parents[1] / "docs" / "sweeps.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", text, flags=re.S)
    designs = []
    for i, b in enumerate(blocks):
        spec = _spec(tmp_path, b, f"ex{i}.toml")
        designs.append(spec.design)
        assert spec.resolve()[0]
    assert sorted(designs) == sorted(["grid", "points", "random", "lhs", "sobol"])
