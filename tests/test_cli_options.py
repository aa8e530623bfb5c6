"""The command line's option declarations: ranged numbers refused by typer before any work with
a message naming the option, the value and the range; boolean flags shown as flags in --help."""

import re

import pytest
from typer.testing import CliRunner

from anguilliform.cli import app

WIDE = {"COLUMNS": "200"}  # no wrapping inside typer's error panel


def _message(stderr: str) -> str:
    """typer's error panel as one line: box characters dropped, whitespace collapsed."""
    return " ".join(re.sub(r"[│╭╮╰╯─]", " ", stderr).split())


def _invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args], env=WIDE)


@pytest.fixture
def no_work(monkeypatch):
    """Every library entry point the commands below could reach fails the test if called."""
    import anguilliform.experiments.calibrate as cal
    import anguilliform.experiments.protocols as protocols
    import anguilliform.experiments.readings as readings
    import anguilliform.experiments.reproduce as reproduce
    import anguilliform.experiments.sweep as sweep
    import anguilliform.experiments.what_it_takes_report as takes
    import anguilliform.viz.plotting as plotting

    def refuse(*a, **k):
        pytest.fail("work started before the option was checked")

    for mod, name in [
        (cal, "calibrate"),
        (protocols, "isometric"),
        (protocols, "sine"),
        (protocols, "work_loop"),
        (readings, "readings_search"),
        (reproduce, "reproduce"),
        (sweep, "run_sweep"),
        (sweep, "load_sweep"),
        (plotting, "animate"),
        (takes, "what_would_it_take"),
    ]:
        monkeypatch.setattr(mod, name, refuse)


RANGE_CASES = [
    # (args, option, value as printed, allowed range as printed)
    (["animate", "missing.nc", "--fps", "0"], "--fps", "0", "1 <= value <= 120"),
    (["animate", "missing.nc", "--every", "20000"], "--every", "20000", "1 <= value <= 10000"),
    (["calibrate", "--target", "0"], "--target", "0", "0.01 <= value <= 10.0"),
    (["sweep", "spec.toml", "--jobs", "0"], "--jobs", "0", "1 <= value <= 1024"),
    (["readings-search", "-j", "1025"], "--jobs", "1025", "1 <= value <= 1024"),
    (["what-would-it-take", "--limit", "0"], "--limit", "0", "1 <= value <= 1000"),
    (["reproduce", "--jobs", "-3"], "--jobs", "-3", "1 <= value <= 1024"),
    (
        ["muscle", "sine", "--phase", "0.5", "--phase", "1.5"],
        "--phase",
        "1.5",
        "0.0 <= value <= 1.0",
    ),
    (["muscle", "sine", "--amplitude", "2"], "--amplitude", "2", "0.0 <= value <= 1.0"),
    (["muscle", "sine", "--frequency", "1e3"], "--frequency", "1e3", "0.001 <= value <= 100.0"),
    (["muscle", "sine", "--duty", "1"], "--duty", "1", "0.001 <= value <= 0.999"),
    (["muscle", "workloop", "--n-phases", "1"], "--n-phases", "1", "2 <= value <= 1000"),
    (["muscle", "workloop", "--amplitude", "-0.1"], "--amplitude", "-0.1", "0.0 <= value <= 1.0"),
    (["muscle", "isometric", "--tetanus", "0"], "--tetanus", "0", "0.001 <= value <= 100.0"),
    (
        ["muscle", "isometric", "--duration", "5000"],
        "--duration",
        "5000",
        "0.001 <= value <= 1000.0",
    ),
    (["muscle", "isometric", "--lengths", "2.7,20"], "--lengths", "20.0", "0.5 <= value <= 10.0"),
    (["muscle", "workloop", "--loops", "0.2,1.5"], "--loops", "1.5", "0.0 <= value <= 1.0"),
]


@pytest.mark.parametrize(
    "args,option,value,allowed", RANGE_CASES, ids=[" ".join(c[0][:3]) for c in RANGE_CASES]
)
def test_out_of_range_is_refused_before_work(
    tmp_path, monkeypatch, no_work, args, option, value, allowed
):
    monkeypatch.chdir(tmp_path)
    r = _invoke(args)
    assert r.exit_code == 2, r.output
    msg = _message(r.stderr)
    assert f"Invalid value for '{option}'" in msg, msg
    assert f"{value} is not in the range {allowed}" in msg, msg
    assert "Traceback" not in r.output
    assert list(tmp_path.iterdir()) == []  # nothing written


@pytest.mark.parametrize(
    "args,option,allowed",
    [
        (["muscle", "sine", "--duty", "nan"], "--duty", "0.001 <= value <= 0.999"),
        (["calibrate", "--target", "nan"], "--target", "0.01 <= value <= 10.0"),
        (["muscle", "isometric", "--lengths", "2.7,nan"], "--lengths", "0.5 <= value <= 10.0"),
    ],
)
def test_nan_is_named_not_a_number(tmp_path, monkeypatch, no_work, args, option, allowed):
    monkeypatch.chdir(tmp_path)
    r = _invoke(args)
    assert r.exit_code == 2, r.output
    msg = _message(r.stderr)
    assert f"Invalid value for '{option}': nan is not a number (allowed: {allowed})" in msg, msg


@pytest.mark.parametrize(
    "args,option,words",
    [
        (["animate", "x.nc", "--fps", "2.5"], "--fps", "'2.5' is not an integer"),
        (["muscle", "sine", "--duty", "half"], "--duty", "'half' is not a number"),
        (
            ["muscle", "isometric", "--lengths", "2.7,abc"],
            "--lengths",
            "'2.7,abc': expected comma-separated numbers (mm)",
        ),
    ],
)
def test_not_a_number_is_named(tmp_path, monkeypatch, no_work, args, option, words):
    monkeypatch.chdir(tmp_path)
    r = _invoke(args)
    assert r.exit_code == 2, r.output
    msg = _message(r.stderr)
    assert f"Invalid value for '{option}'" in msg and words in msg, msg


def test_duration_shorter_than_tetanus_is_refused(tmp_path, monkeypatch, no_work):
    monkeypatch.chdir(tmp_path)
    r = _invoke(["muscle", "isometric", "--tetanus", "0.5", "--duration", "0.2"])
    assert r.exit_code == 2, r.output
    msg = _message(r.stderr)
    assert "Invalid value for '--duration'" in msg
    assert "0.2 is not in the range --tetanus (0.5) <= value <= 1000.0" in msg
    assert list(tmp_path.iterdir()) == []


def test_in_range_values_reach_the_library(monkeypatch, tmp_path):
    """The bounds are inclusive and the parsed values (int, float, list) arrive unchanged."""
    import anguilliform.experiments.protocols as protocols

    seen = {}

    class Reached(Exception):
        pass

    def fake_sine(params, phases, **kw):
        seen.update(phases=phases, **kw)
        raise Reached

    monkeypatch.setattr(protocols, "sine", fake_sine)
    monkeypatch.chdir(tmp_path)
    r = _invoke(
        [
            "muscle",
            "sine",
            "--phase",
            "0",
            "--phase",
            "1",
            "--amplitude",
            "1",
            "--frequency",
            "0.001",
            "--duty",
            "0.999",
        ]
    )
    assert isinstance(r.exception, Reached), r.output
    assert seen == {"phases": [0.0, 1.0], "amplitude_mm": 1.0, "frequency": 0.001, "duty": 0.999}


COMMANDS = [
    [],
    ["run"],
    ["presets"],
    ["plot"],
    ["animate"],
    ["calibrate"],
    ["reproduce"],
    ["sweep"],
    ["sweep-report"],
    ["readings-search"],
    ["what-would-it-take"],
    ["muscle"],
    ["muscle", "isometric"],
    ["muscle", "sine"],
    ["muscle", "workloop"],
    ["muscle", "fit"],
]


@pytest.mark.parametrize("command", COMMANDS, ids=[" ".join(c) or "app" for c in COMMANDS])
def test_help_shows_flags_as_flags(command):
    r = _invoke([*command, "--help"])
    assert r.exit_code == 0, r.output
    assert "<bool>" not in r.stdout
    assert "--help" in r.stdout


def test_help_shows_the_ranges():
    r = _invoke(["muscle", "sine", "--help"])
    assert "[0.001<=x<=0.999]" in r.stdout and "--duty" in r.stdout
    r = _invoke(["sweep", "--help"])
    line = next(ln for ln in r.stdout.splitlines() if "--keep-runs" in ln)
    assert "keep every run's NetCDF file" in line
    assert "[1<=x<=1024]" in r.stdout
