"""The command line's start-up is light: the modules that ``--version`` and every ``--help``
import (a structural check, not a timing: benchmarks/startup.py measures the time), and the
package's public names, imported on first use, are the library's own objects."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: Libraries that cost start-up (numba alone ~0.5 s) and that no --version or --help needs.
HEAVY = ("numba", "xarray", "matplotlib", "scipy", "pandas", "numpy", "pydantic", "netCDF4")


def _imported(code: str) -> set[str]:
    """The modules a fresh interpreter has imported after running ``code``."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    run = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=False
    )
    assert run.returncode == 0, run.stderr
    return set(json.loads(run.stdout.splitlines()[-1]))


def _heavy(modules: set[str]) -> list[str]:
    return sorted({m.split(".")[0] for m in modules} & set(HEAVY))


def _cli(*argvs: list[str]) -> str:
    """Code that runs the command line once per argv, as the ``anguilliform`` script does."""
    return (
        "import contextlib, io\n"
        "from anguilliform.cli import app\n"
        f"for argv in {list(argvs)!r}:\n"
        "    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
        "        app(argv, prog_name='anguilliform')\n"
    )


def test_version_imports_no_heavy_library():
    mods = _imported(_cli(["--version"]))
    assert "anguilliform.cli" in mods  # the probe did import the command line
    assert not _heavy(mods), _heavy(mods)


def test_every_help_imports_no_heavy_library():
    """``--help`` and ``COMMAND --help`` for every command and subcommand, in one interpreter:
    what none of them imports, together, is what each of them does not."""
    import typer.main

    from anguilliform.cli import app

    group = typer.main.get_command(app)
    argvs = [["--help"]]
    for name, cmd in group.commands.items():  # type: ignore[attr-defined]
        argvs.append([name, "--help"])
        argvs += [[name, sub, "--help"] for sub in getattr(cmd, "commands", {})]
    assert len(argvs) > 15  # every command was found
    mods = _imported(_cli(*argvs))
    assert "typer.rich_utils" in mods  # typer's help did render
    assert not _heavy(mods), _heavy(mods)


def test_import_package_is_light():
    mods = _imported("import anguilliform")
    assert not _heavy(mods), _heavy(mods)
    assert "importlib.metadata" not in mods  # the version is read when asked


@pytest.mark.parametrize(
    ("name", "module"),
    [
        ("simulate", "anguilliform.driver"),
        ("open_result", "anguilliform.driver"),
        ("Result", "anguilliform.driver"),
        ("load_config", "anguilliform.config"),
        ("Config", "anguilliform.config"),
        ("ConfigError", "anguilliform.config"),
        ("Swimmer", "anguilliform.model.swimmer"),
        ("muscle_parameters", "anguilliform.model.muscle"),
    ],
)
def test_public_names_are_the_library_objects(name, module):
    import importlib

    import anguilliform

    assert getattr(anguilliform, name) is getattr(importlib.import_module(module), name)


def test_public_api_complete_and_errors_for_unknown_names():
    import importlib

    import anguilliform
    from anguilliform._version import package_version

    lazy = anguilliform._LAZY
    for name in anguilliform.__all__:  # each the object of the module _LAZY names, or a subpackage
        got = getattr(anguilliform, name)
        if name in lazy:
            assert got is getattr(importlib.import_module(lazy[name], "anguilliform"), name), name
        else:
            assert got is importlib.import_module(f"anguilliform.{name}"), name
    assert set(anguilliform.__all__) <= set(dir(anguilliform))
    assert anguilliform.__version__ == package_version()
    assert anguilliform.driver.__name__ == "anguilliform.driver"  # subpackages as attributes
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        anguilliform.no_such_name  # noqa: B018
    with pytest.raises(ImportError):
        from anguilliform import no_such_name  # noqa: F401
