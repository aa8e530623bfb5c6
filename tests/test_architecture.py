"""The package's layers (docs/architecture.md): no module imports from a layer above its own,
and there are no import cycles between subpackages."""

import ast
from pathlib import Path

import pytest

import anguilliform

ROOT = Path(anguilliform.__file__).parent
# lowest first; a module may import its own layer and the layers below it
LAYERS = [
    {"_version", "_io", "units", "config"},
    {"model"},
    {"numerics"},
    {"analysis"},
    {"driver"},
    {"viz"},
    {"experiments"},
    {"cli", "sweep", "explore", "__init__", "__main__"},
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


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(name: str) -> bool:
    base = ROOT.joinpath(*name.split(".")) if name else ROOT
    return base.with_suffix(".py").exists() or (base / "__init__.py").exists()


def _executed_imports(path: Path) -> set[str]:
    """Modules of the package (dotted, relative to it) that importing this file executes: every
    import statement except those under ``if TYPE_CHECKING:`` (never run)."""
    tree = ast.parse(path.read_text())
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.update(id(n) for b in node.body for n in ast.walk(b))
    own = _module_name(path).split(".") if _module_name(path) else []
    pkg = own if path.name == "__init__.py" else own[:-1]
    found = set()
    for node in ast.walk(tree):
        if id(node) in skip or not isinstance(node, ast.ImportFrom | ast.Import):
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - (node.level - 1)]
            elif node.module and node.module.split(".")[0] == "anguilliform":
                base = []
            else:
                continue
            mod = [*base, *(p for p in (node.module or "").split(".") if p and p != "anguilliform")]
            if node.module and node.module.startswith("anguilliform"):
                mod = node.module.split(".")[1:]
            for a in node.names:  # `from pkg import submodule` imports the submodule
                if _is_module(".".join([*mod, a.name])):
                    found.add(".".join([*mod, a.name]))
            found.add(".".join(mod))
        else:
            found.update(
                ".".join(a.name.split(".")[1:])
                for a in node.names
                if a.name.startswith("anguilliform.")
            )
    return found


def test_no_import_cycles():
    """Tarjan's strongly connected components of the module graph: each must be one module."""
    graph = {_module_name(p): _executed_imports(p) for p in ROOT.rglob("*.py")}
    # importing a.b.c runs a/__init__ and a/b/__init__ first: a package's own submodules importing
    # it is that order, not a cycle, so the edge from a submodule to its enclosing package is dropped
    for mod, deps in graph.items():
        graph[mod] = {d for d in deps if d != mod and not mod.startswith(d + ".") and d != ""}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, cycles


def test_modules_and_functions_are_short():
    """No module over 400 lines; no function over 80 lines except compiled (numba) kernels, which
    are flat loops kept whole so that they compile to one tight function."""
    long_modules, long_functions = [], []
    for path in ROOT.rglob("*.py"):
        text = path.read_text()
        if text.count("\n") > 400:
            long_modules.append(f"{path.relative_to(ROOT)}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = node.end_lineno - node.lineno + 1
                compiled = any("njit" in ast.unparse(d) for d in node.decorator_list)
                if length > 80 and not compiled:
                    long_functions.append(f"{path.relative_to(ROOT)}::{node.name}: {length}")
    assert not long_modules and not long_functions, long_modules + long_functions


def test_the_cycle_and_length_checks_can_fail(tmp_path, monkeypatch):
    import tests.test_architecture as arch

    pkg = tmp_path / "anguilliform"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from .a import f\n")
    (pkg / "sub" / "a.py").write_text("from . import b\n\ndef f():\n    pass\n")
    (pkg / "sub" / "b.py").write_text("from anguilliform.sub.a import f\n")
    (pkg / "c.py").write_text("def g():\n" + "    x = 1\n" * 80)
    (pkg / "d.py").write_text("\n" * 411)
    (pkg / "e.py").write_text("@njit\ndef k():\n" + "    x = 1\n" * 90)  # a kernel may be long
    monkeypatch.setattr(arch, "ROOT", pkg)
    with pytest.raises(AssertionError, match=r"sub\.a.*sub\.b"):
        arch.test_no_import_cycles()
    with pytest.raises(AssertionError) as info:
        arch.test_modules_and_functions_are_short()
    assert str(info.value).startswith("['d.py: 411 lines', 'c.py::g: 81']")


def _compiled_kernels():
    """Every numba dispatcher defined in the model and numerics subpackages, by qualified name."""
    import importlib
    import pkgutil

    from numba.core.registry import CPUDispatcher

    found = {}
    for sub in ("model", "numerics"):
        pkg = importlib.import_module(f"anguilliform.{sub}")
        for info in pkgutil.iter_modules(pkg.__path__):
            mod = importlib.import_module(f"anguilliform.{sub}.{info.name}")
            for name, obj in vars(mod).items():
                if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == mod.__name__:
                    found[f"{mod.__name__}.{name}"] = obj
    return found


def test_every_compiled_kernel_uses_numpy_error_model():
    # numba's default error model ('python') tests every float division for a zero divisor, to
    # raise ZeroDivisionError: in the muscle kernel that cost a third of a right-hand-side call at
    # N = 100 (benchmarks/rhs_call.py). With 'numpy' a zero divisor gives inf/nan, which the
    # integrators' finiteness checks report with the time and the quantity.
    kernels = _compiled_kernels()
    assert {
        "anguilliform.model.rhs.rhs_kernel",
        "anguilliform.model.muscle._muscle_point",
        "anguilliform.numerics.control.rms_norm",
    } <= set(kernels)
    python_model = sorted(
        name for name, k in kernels.items() if k.targetoptions.get("error_model") != "numpy"
    )
    assert python_model == []


# hot inner kernels of the W-solve, called per stage from inside the step loops: their workspace
# arrays are separate arguments (a tuple of arrays costs a reference-count pair per call)
_MANY_ARGS = {"anguilliform.numerics.wsolve.w_factor", "anguilliform.numerics.wsolve.chain_solve"}


def test_compiled_numerics_take_at_most_eight_arguments():
    # the integrators' contract (numerics/contract.py): options and results as records, so that
    # no compiled call of numerics/ takes more than 8 positional arguments (docs/architecture.md)
    many = sorted(
        name
        for name, k in _compiled_kernels().items()
        if name.startswith("anguilliform.numerics.")
        and k.py_func.__code__.co_argcount > 8
        and name not in _MANY_ARGS
    )
    assert many == []
    assert {
        "anguilliform.numerics.drive.dopri5_segments",
        "anguilliform.numerics.dopri5.dopri5",
    } <= set(_compiled_kernels())
