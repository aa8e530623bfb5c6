"""The flow experiments' module CLIs refuse a bad input in one line (the option, its value and the
allowed range) with exit 2, before any lattice is built."""

from __future__ import annotations

import sys

import pytest

pytest.importorskip("lbmpy")

from anguilliform.experiments import cfd_cylinder, cfd_stokes, cfd_towed


def _no_lattice(*args, **kwargs):
    raise AssertionError("a lattice was built before the input was checked")


@pytest.mark.parametrize(
    ("module", "argv", "words"),
    [
        (cfd_cylinder, ["--diameter", "-4"], ["--diameter = -4", ">= 4"]),
        (cfd_cylinder, ["--diameter", "8", "--steps", "0"], ["--steps = 0", ">= 2"]),
        (cfd_cylinder, ["--speed", "0.9"], ["--speed = 0.9", "<= 0.2"]),
        (cfd_cylinder, ["--speed", "-0.1"], ["--speed = -0.1", "0 < speed"]),
        (cfd_cylinder, ["--length", "3"], ["--length = 3.0", ">= 10"]),
        (cfd_cylinder, ["--width", "0.5"], ["--width = 0.5", ">= 2"]),
        (cfd_stokes, ["circle", "--box", "-16"], ["--box = -16", ">= 8"]),
        (cfd_stokes, ["link", "--box", "48", "4"], ["--box = 4", ">= 8"]),
        (cfd_towed, ["--steps", "0"], ["steps = 0", ">= 1"]),
        (cfd_cylinder, ["--cells", "8"], ["unrecognized arguments: --cells 8"]),
        (
            cfd_towed,
            ["--cells", "-3"],
            ["fluid.cells_per_length = -3", "greater than or equal to 8"],
        ),
    ],
)
def test_a_bad_input_is_one_line_and_exit_2_before_any_work(
    module, argv, words, monkeypatch, capsys
) -> None:
    monkeypatch.setattr(module, "Lattice", _no_lattice, raising=False)
    monkeypatch.setattr(sys, "argv", [module.__name__, *argv])
    with pytest.raises(SystemExit) as exc:
        module.main()
    assert exc.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines  # no usage block before the error
    err = lines[0]
    assert ": error: " in err and err.endswith("(--help lists the options)")
    for w in words:
        assert w in err, err


def test_the_documented_cylinder_cases_pass_the_checks() -> None:
    for length, width in ((20.0, 8.0), (32.0, 16.0)):
        cfd_cylinder.check_inputs(16, 0.1, length, width, 2.0, 20000)
    cfd_cylinder.check_inputs(8, 0.1, 20.0, 8.0, 2.0, 4000)


def test_the_wake_figure_module_refuses_a_missing_file(tmp_path, capsys) -> None:
    from anguilliform.viz import flow

    with pytest.raises(SystemExit) as exc:
        flow.main([str(tmp_path / "missing.nc"), str(tmp_path / "out.png")])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.nc' does not exist" in err[0]
    assert not (tmp_path / "out.png").exists()


@pytest.mark.parametrize("which", ["gpu", "extra"])
def test_run_refuses_a_missing_engine_in_one_line_with_exit_2(which, monkeypatch, tmp_path) -> None:
    """`anguilliform run` with fluid.target = 'gpu' and no usable device (or without the cfd
    extra): the engine's one-line refusal, exit 2, no traceback and no file."""
    from typer.testing import CliRunner

    import anguilliform.driver.coupled_run as coupled_run
    from anguilliform.cli import app
    from anguilliform.model.flow import CFD_MISSING, GPU_MISSING

    message = GPU_MISSING.format(why="but no device is visible") if which == "gpu" else CFD_MISSING

    def missing(target: str = "cpu"):
        raise ImportError(message)

    monkeypatch.setattr(coupled_run, "require_engine", missing)
    out = tmp_path / "g.nc"
    args = ["run", "control", "--set", "fluid.model=navier_stokes", "--set",
            "fluid.cells_per_length=24", "--set", f"fluid.target={'gpu' if which == 'gpu' else 'cpu'}",
            "--t-end", "1", "-o", str(out)]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert message.split("(")[0] in " ".join(result.output.split())
    assert not out.exists()


def test_a_refusal_prints_its_brackets_as_they_are(capsys) -> None:
    """The CLI's one-line error prints the message verbatim: a list of values such as
    ``[np.float64(0.5), 1.0]`` is not taken for rich markup (which would drop it)."""
    import typer

    from anguilliform.cli._common import fail

    with pytest.raises(typer.Exit) as exc:
        fail("initial: values [np.float64(0.5), 1.0] and [bold] differ")
    assert exc.value.exit_code == 2
    assert capsys.readouterr().err.strip() == (
        "error: initial: values [np.float64(0.5), 1.0] and [bold] differ"
    )
