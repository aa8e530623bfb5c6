"""The package's layers (docs/architecture.md): no module imports from a layer above its own."""

import ast
from pathlib import Path

import anguilliform

ROOT = Path(anguilliform.__file__).parent
# lowest first; a module may import its own layer and the layers below it
LAYERS = [
    {"_version", "units", "config"},  # parameters
    {"state", "muscle", "activation", "_kernels", "model"},  # physics
    {"_integrate", "_reference"},  # numerics
    {"analysis", "reactive", "claims"},  # analysis of result datasets
    {"simulate"},  # the driver and the result
    {"plotting"},  # figures
    {
        "extension",
        "calibrate",
        "protocols",
        "_workers",
        "sweep",
        "report",
        "paper",
        "readings",
        "fluid_study",
        "reproduce",
    },  # experiments
    {"cli", "__init__", "__main__"},  # interface
]
RANK = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _unit(path: Path) -> str:
    """The top-level unit (subpackage or module) of a file of the package."""
    rel = path.relative_to(ROOT).with_suffix("").parts
    return rel[0]


def _imports(path: Path) -> set[str]:
    """Top-level units of the package imported by one file (relative and absolute imports)."""
    tree = ast.parse(path.read_text())
    pkg = list(path.relative_to(ROOT).with_suffix("").parts)[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                parts = [*base, *(node.module.split(".") if node.module else [])]
                if parts:
                    found.add(parts[0])
                else:  # from . import x (at the top level): x is the unit
                    found.update(a.name for a in node.names)
            elif node.module and node.module.split(".")[0] == "anguilliform":
                parts = node.module.split(".")[1:]
                found.update([parts[0]] if parts else [a.name for a in node.names])
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "anguilliform" and len(parts) > 1:
                    found.add(parts[1])
    return found


def test_every_unit_has_a_layer():
    units = {_unit(p) for p in ROOT.rglob("*.py")}
    assert units <= set(RANK), f"modules without a layer: {sorted(units - set(RANK))}"


def test_no_import_from_a_higher_layer():
    bad = []
    for path in ROOT.rglob("*.py"):
        own = _unit(path)
        for dep in _imports(path):
            if dep in RANK and RANK[dep] > RANK[own]:
                bad.append(f"{path.relative_to(ROOT)} imports {dep}")
    assert not bad, bad


def test_the_checker_sees_relative_absolute_and_lazy_imports(tmp_path, monkeypatch):
    import tests.test_architecture as arch

    pkg = tmp_path / "anguilliform"
    pkg.mkdir()
    (pkg / "analysis.py").write_text(
        "from .config import Config\n"
        "import anguilliform.plotting\n"
        "def f():\n    from . import simulate\n    from anguilliform.cli import app\n"
    )
    monkeypatch.setattr(arch, "ROOT", pkg)
    assert arch._imports(pkg / "analysis.py") == {"config", "plotting", "simulate", "cli"}
