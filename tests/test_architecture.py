"""The package's layers (docs/architecture.md): no module imports from a layer above its own,
and there are no import cycles between subpackages."""

import ast
from pathlib import Path

import anguilliform

ROOT = Path(anguilliform.__file__).parent
# lowest first; a module may import its own layer and the layers below it
LAYERS = [
    {"_version", "_io", "units", "config"},
    {"model"},
    {"numerics"},
    {"analysis"},
    {"simulate", "results", "_guards", "_segments"},
    {"viz"},
    {"experiments"},
    {"cli", "__init__", "__main__"},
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
